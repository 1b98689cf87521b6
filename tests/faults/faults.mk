# Fault injection: the fault-injection build of the PLC and the
# campaign. Included by the top-level Makefile.
#
#   build/bin/plc-fi   firmware/app/plc.cpp with -DPLC_FAULT_INJECTION: the
#                      same channel process plus `--fi MODE:AFTER[:PARAM]`
#                      (firmware/app/fault_injection.hpp); never shipped.
#   make faults        the whole campaign on vcan (tests/faults/campaign):
#                      matrix printed and written to out/faults.md.
#   FAULTS_CASES=...   a subset (case names, comma-separated).

PLC_FI := $(BIN)/plc-fi
PLC_FI_OBJ := $(OBJ)/fi/firmware/app/plc.o

$(PLC_FI_OBJ): firmware/app/plc.cpp
	@mkdir -p $(@D)
	@echo "  CXX_A $@ (fault injection)"
	$(Q)$(CXX_A) $(CPPFLAGS) $(CXXFLAGS) $(EMBEDDED) -DPLC_FAULT_INJECTION -c $< -o $@

$(PLC_FI): $(PLC_FI_OBJ) $(PROJECT_LIBS)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)$(CXX_A) $(LDFLAGS) $< $(PROJECT_LIBS) $(LDLIBS) -o $@

all: $(PLC_FI)

.PHONY: faults
faults: deps
	@$(MAKE) --no-print-directory all
	@tests/faults/campaign $(BUILD)
