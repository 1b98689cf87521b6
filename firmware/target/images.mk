# The flashed images (included by the Makefile after board.mk and libs.mk):
#
#   build/target/plc-a.elf        channel A's firmware: everything by g++
#   build/target/plc-b.elf        channel B's firmware: everything by clang++
#   build/target/param-ga_ol.bin  the parameter image of the shipped cell
#                                 (plc-param; flashed as a block of its own)
#
# Both images are the same source above the board: the flashed front end
# (firmware/flashed), the parameter image's decoder, the engine and voter,
# and one channel; image_a.cpp / image_b.cpp choose the channel. Each image
# is checked after linking (scripts/target-symbols-check): one that has
# malloc, operator new or the exception machinery in it is deleted and the
# build fails. `make target` builds them; `make target-size` reports text,
# data, bss and the stack figures.

.PHONY: target target-size target-test

TARGET_IMAGE_SRC := firmware/flashed/flashed_plc.cpp firmware/flashed/image_check.cpp \
                    firmware/engine/line_log.cpp \
                    firmware/engine/event_line.cpp firmware/config/param_image.cpp \
                    firmware/target/main.cpp
IMAGE_A_OBJ := $(patsubst %.cpp,$(TARGET_OUT)/obj-a/%.o,$(TARGET_IMAGE_SRC) firmware/target/image_a.cpp)
IMAGE_B_OBJ := $(patsubst %.cpp,$(TARGET_OUT)/obj-b/%.o,$(TARGET_IMAGE_SRC) firmware/target/image_b.cpp)
PLC_A_ELF := $(TARGET_OUT)/plc-a.elf
PLC_B_ELF := $(TARGET_OUT)/plc-b.elf
SHIPPED_PARAM := $(TARGET_OUT)/param-ga_ol.bin

target: $(PLC_A_ELF) $(PLC_B_ELF) $(SHIPPED_PARAM)

$(PLC_A_ELF): $(IMAGE_A_OBJ) $(TARGET_LIBPLC_A) $(LIB_BOARD_A) $(TARGET_LD_SCRIPT) scripts/target-symbols-check scripts/image-crc
	$(call link_image,$(IMAGE_A_OBJ) $(TARGET_LIBPLC_A),$(LIB_BOARD_A))

$(PLC_B_ELF): $(IMAGE_B_OBJ) $(TARGET_LIBPLC_B) $(TARGET_LIBCCD) $(LIB_BOARD_B) $(TARGET_LD_SCRIPT) scripts/target-symbols-check scripts/image-crc
	$(call link_image,$(IMAGE_B_OBJ) $(TARGET_LIBPLC_B) $(TARGET_LIBCCD),$(LIB_BOARD_B))

$(SHIPPED_PARAM): config/ga_ol.toml $(BIN)/plc-param
	@mkdir -p $(@D)
	@echo "  PARAM $@"
	$(Q)$(BIN)/plc-param --config $< --output $@ >/dev/null

# The flashed pair on vcan in the guest (scripts/target-test says what runs).
target-test: deps
	@$(MAKE) --no-print-directory all
	@scripts/target-test $(BUILD)

target-size: target
	@scripts/target-size $(PLC_A_ELF) $(PLC_B_ELF)
