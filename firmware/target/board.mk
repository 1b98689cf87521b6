# The board layer of the flashed build (hal/target and firmware/target's
# start-up and run time), compiled by both target compilers:
#
#   build/target/libboard-a.a   aarch64-linux-gnu-g++ (channel A's image)
#   build/target/libboard-b.a   clang++ --target=aarch64-none-elf (channel B's)
#   build/target/board-smoke.elf  the board's smoke image (g++), checked by
#                               tests/target/board_smoke.sh
#
# Every image is checked after linking by scripts/target-symbols-check: an
# image that has malloc, operator new or the exception machinery in it is
# deleted and the build fails.
#
# Included by the top-level Makefile after toolchain.mk.

.PHONY: target-board
# hal/can_port.cpp: the status names and error-frame rules every port shares.
BOARD_SRC := hal/can_port.cpp $(wildcard hal/target/*.cpp) firmware/target/runtime.cpp
BOARD_ASM := firmware/target/start.S
BOARD_OBJ_A := $(patsubst %.cpp,$(TARGET_OUT)/obj-a/%.o,$(BOARD_SRC)) \
               $(patsubst %.S,$(TARGET_OUT)/obj-a/%.o,$(BOARD_ASM))
BOARD_OBJ_B := $(patsubst %.cpp,$(TARGET_OUT)/obj-b/%.o,$(BOARD_SRC)) \
               $(patsubst %.S,$(TARGET_OUT)/obj-b/%.o,$(BOARD_ASM))
LIB_BOARD_A := $(TARGET_OUT)/libboard-a.a
LIB_BOARD_B := $(TARGET_OUT)/libboard-b.a
BOARD_SMOKE := $(TARGET_OUT)/board-smoke.elf
# The same image from clang++ and libboard-b.a: channel B's board layer links and runs too.
BOARD_SMOKE_B := $(TARGET_OUT)/board-smoke-b.elf
TARGET_LD_SCRIPT := firmware/target/target.ld
TARGET_LDFLAGS := -T $(TARGET_LD_SCRIPT) --gc-sections -static -nostdlib --orphan-handling=error

target-board: $(LIB_BOARD_A) $(LIB_BOARD_B) $(BOARD_SMOKE) $(BOARD_SMOKE_B)

# C++ objects: the pattern rules of libs.mk (one rule per compiler for every
# target object).

$(TARGET_OUT)/obj-a/%.o: %.S
	@mkdir -p $(@D)
	@echo "  TAS   $@"
	$(Q)$(TARGET_GCC) $(TARGET_ARCH) -Werror -c $< -o $@

$(TARGET_OUT)/obj-b/%.o: %.S
	@mkdir -p $(@D)
	@echo "  TCLAS $@"
	$(Q)$(TARGET_CLANG) $(TARGET_ARCH) -Werror -c $< -o $@

$(LIB_BOARD_A): $(BOARD_OBJ_A)
$(LIB_BOARD_B): $(BOARD_OBJ_B)
$(LIB_BOARD_A) $(LIB_BOARD_B):
	@mkdir -p $(@D)
	@echo "  AR    $@"
	$(Q)rm -f $@ && ar rcs $@ $^

# The whole board library (start-up, vectors and run time have no caller
# that would pull them out of the archive); --gc-sections drops the unused.
# link_image OBJECT,LIBRARY: the image, its symbol check, then the CRC-32
# of its code and constants recorded in it (scripts/image-crc).
define link_image
	@echo "  TLD   $@"
	$(Q)$(TARGET_LD) $(TARGET_LDFLAGS) $(1) --whole-archive $(2) --no-whole-archive \
	  $(TARGET_LIBS) -Map $@.map -o $@.tmp
	$(Q)scripts/target-symbols-check $@.tmp || { rm -f $@.tmp; exit 1; }
	$(Q)scripts/image-crc $@.tmp >/dev/null || { rm -f $@.tmp; exit 1; }
	$(Q)mv $@.tmp $@
endef

SMOKE_OBJ_A := $(TARGET_OUT)/obj-a/firmware/target/board_smoke.o
SMOKE_OBJ_B := $(TARGET_OUT)/obj-b/firmware/target/board_smoke.o
$(BOARD_SMOKE): $(SMOKE_OBJ_A) $(LIB_BOARD_A) $(TARGET_LD_SCRIPT) scripts/target-symbols-check scripts/image-crc
	$(call link_image,$(SMOKE_OBJ_A),$(LIB_BOARD_A))
$(BOARD_SMOKE_B): $(SMOKE_OBJ_B) $(LIB_BOARD_B) $(TARGET_LD_SCRIPT) scripts/target-symbols-check scripts/image-crc
	$(call link_image,$(SMOKE_OBJ_B),$(LIB_BOARD_B))

-include $(shell find $(TARGET_OUT) -name '*.d' 2>/dev/null)
