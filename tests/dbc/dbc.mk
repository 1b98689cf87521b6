# The CAN database of the ICD, included by the top-level Makefile after its
# own rules. Targets:
#   dbc          write can_protocol/plc.dbc from $(BIN)/plc-dbc (firmware/app/plc_dbc.cpp,
#                built by `all` like every program); commit the result
#   dbc-check    tests/cli/dbc.sh alone: the committed file against the generator, and
#                canmatrix's decoding through it against the codec's (run-tests runs it too)
.PHONY: dbc dbc-check

DBC_FILE := can_protocol/plc.dbc

dbc: $(BIN)/plc-dbc
	@echo "  DBC   $(DBC_FILE)"
	$(Q)$(BIN)/plc-dbc --output $(DBC_FILE)

dbc-check: $(BIN)/plc-dbc $(SIM_APP)
	@bash tests/cli/dbc.sh $(BUILD)
