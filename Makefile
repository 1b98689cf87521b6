# Dual-channel safety PLC for high-velocity walk-through programming.
#
# Non-recursive GNU Makefile: objects under $(BUILD)/obj, binaries under
# $(BUILD)/bin, automatic header dependencies (-MMD -MP), parallel-safe.
# Channel A and the rest are built by $(CXX_A) (g++), channel B by $(CXX_B)
# (clang++): compiler diversity between the two channels.

SHELL := /bin/bash
# One job per core unless the command line sets -j: `make test` on a fresh
# machine builds everything twice (the suite's build and alt-build), and
# serially that is half of its time. Only the top level sets it; sub-makes
# share its jobserver.
ifeq ($(MAKELEVEL),0)
  MAKEFLAGS += -j$(shell nproc 2>/dev/null || echo 1)
endif
# Debian's interpreter first: the project's Python needs Debian's packages
# (python3-matplotlib), which a pyenv or virtualenv shim earlier in PATH does
# not see, and such a shim (a shell script forking dozens of processes) costs
# seconds per start inside the emulated vcan guests.
export PATH := /usr/bin:$(PATH)
BUILD ?= build
CXX_A ?= g++
CXX_B ?= clang++
SAN ?=

OBJ := $(BUILD)/obj
BIN := $(BUILD)/bin
LIB := $(BUILD)/lib
TESTBIN := $(BUILD)/tests

WARNINGS := -Wall -Wextra -Werror -Wpedantic -Wshadow -Wconversion -Wsign-conversion \
            -Wformat=2 -Wcast-qual -Wold-style-cast -Wnon-virtual-dtor -Wundef \
            -Wdouble-promotion -Wimplicit-fallthrough -Wmissing-declarations
CPPFLAGS := -I. -isystem /usr/include/eigen3 -MMD -MP
# -ffp-contract=off: no fused multiply-add, wherever the build runs (an
# AArch64 host, a -march with FMA): the flashed images are built the same way
# (firmware/target/toolchain.mk), so a check rounds alike on host and board.
CXXFLAGS := -std=c++20 -O2 -g -ffp-contract=off $(WARNINGS)
# channel_a, channel_b, firmware and can_protocol: no exceptions, no RTTI.
EMBEDDED := -fno-exceptions -fno-rtti
LDFLAGS :=
LDLIBS := -lccd -lm

ifeq ($(SAN),1)
  # vptr checks need RTTI, which the embedded code does not have.
  SANFLAGS := -fsanitize=address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all \
              -fno-omit-frame-pointer
  CXXFLAGS += $(SANFLAGS) -O1
  LDFLAGS += $(SANFLAGS)
endif

# `make V=1` shows the full command lines.
ifeq ($(V),1)
  Q :=
else
  Q := @
endif

.DEFAULT_GOAL := all
.PHONY: all test check demo bench lint format sanitize clean deps alt-build

# ---------------------------------------------------------------- modules
CHANNEL_A_SRC := $(wildcard channel_a/*.cpp)
CHANNEL_B_SRC := $(wildcard channel_b/*.cpp)
CAN_PROTOCOL_SRC := $(wildcard can_protocol/*.cpp)
HAL_SRC := $(wildcard hal/*.cpp)
FIRMWARE_SRC := $(wildcard firmware/config/*.cpp firmware/adapt/*.cpp firmware/voter/*.cpp firmware/engine/*.cpp firmware/linux/*.cpp firmware/flashed/*.cpp)
# Host-side tools over the bus and the checks (candump logs, bus timing, both
# channels' checks side by side) -> libtools.a: for the programs, the simulator
# and the tests; the PLC runtime never includes them (scripts/lint checks).
TOOLS_SRC := $(wildcard firmware/tools/*.cpp)
APP_SRC := $(wildcard firmware/app/*.cpp)
TEST_SRC := $(wildcard tests/unit/test_*.cpp)
VCAN_TEST_SRC := $(wildcard tests/vcan/test_*.cpp)
TEST_SUPPORT_SRC := $(wildcard tests/support/*.cpp)
# The plant simulator: sim/*.cpp but its main -> libsim.a, and the
# program build/bin/sim. It has kinematics of its own, on KDL (pkg-config
# orocos_kdl: -lorocos-kdl), never a channel's.
SIM_SRC := $(filter-out sim/app_main.cpp,$(wildcard sim/*.cpp))

obj_of = $(patsubst %.cpp,$(OBJ)/%.o,$(1))

CHANNEL_A_OBJ := $(call obj_of,$(CHANNEL_A_SRC))
CHANNEL_B_OBJ := $(call obj_of,$(CHANNEL_B_SRC))
CAN_PROTOCOL_OBJ := $(call obj_of,$(CAN_PROTOCOL_SRC))
HAL_OBJ := $(call obj_of,$(HAL_SRC))
FIRMWARE_OBJ := $(call obj_of,$(FIRMWARE_SRC))
TOOLS_OBJ := $(call obj_of,$(TOOLS_SRC))
TEST_SUPPORT_OBJ := $(call obj_of,$(TEST_SUPPORT_SRC))
SIM_OBJ := $(call obj_of,$(SIM_SRC))

LIB_CHANNEL_A := $(LIB)/libchannel_a.a
LIB_CHANNEL_B := $(LIB)/libchannel_b.a
LIB_FIRMWARE := $(LIB)/libfirmware.a
LIB_CAN_PROTOCOL := $(LIB)/libcan_protocol.a
LIB_HAL := $(LIB)/libhal.a
# Link order: upper layers first.
PROJECT_LIBS := $(LIB_FIRMWARE) $(LIB_CHANNEL_A) $(LIB_CHANNEL_B) $(LIB_CAN_PROTOCOL) $(LIB_HAL)
# The tools sit above the runtime (firmware/tools uses firmware/adapt, the channels, can_protocol).
LIB_TOOLS := $(LIB)/libtools.a
# The simulator library sits above them all; it needs KDL.
LIB_SIM := $(LIB)/libsim.a
SIM_LDLIBS := -lorocos-kdl
SIM_APP := $(BIN)/sim

# firmware/app/plc_limits.cpp -> build/bin/plc-limits
APPS := $(patsubst firmware/app/%.cpp,$(BIN)/%,$(subst _,-,$(APP_SRC)))
TESTS := $(patsubst tests/unit/%.cpp,$(TESTBIN)/%,$(TEST_SRC))
# Suites that need vcan: run-tests starts them inside scripts/with-vcan.
VCAN_TESTS := $(patsubst tests/vcan/%.cpp,$(TESTBIN)/vcan/%,$(VCAN_TEST_SRC))

# A preloaded shim that makes a process's clock reads fail (tests/vcan).
VCAN_SHIMS := $(TESTBIN)/vcan/shims/clock_fail.so
all: $(APPS) $(SIM_APP) $(TESTS) $(VCAN_TESTS) $(VCAN_SHIMS) vcan-guest target target-board

# ---------------------------------------------------------------- vcan guest
# What scripts/with-vcan's guests need from the build, always under
# build/vcan-guest whatever $(BUILD) is (with-vcan runs `make vcan-guest` itself
# when a piece is missing): the ptrace shim user-mode-linux needs on hosts
# with a large XSAVE area, the probe of that size, and the register-state
# stress program run on the host and in each guest.
VCAN_GUEST := build/vcan-guest
HOST_CFLAGS := -std=c11 -O2 -Wall -Wextra -Werror -Wpedantic -Wshadow -Wconversion
.PHONY: vcan-guest vcan-guest-qemu
vcan-guest: $(VCAN_GUEST)/xstate_shim.so $(VCAN_GUEST)/xstate-size $(VCAN_GUEST)/fp-stress

$(VCAN_GUEST)/xstate_shim.so: scripts/vcan-guest/xstate_shim.c
	@mkdir -p $(@D)
	@echo "  CC    $@"
	$(Q)gcc $(HOST_CFLAGS) -shared -fPIC $< -o $@.tmp && mv $@.tmp $@

$(VCAN_GUEST)/xstate-size: scripts/vcan-guest/xstate_size.c
	@mkdir -p $(@D)
	@echo "  CC    $@"
	$(Q)gcc $(HOST_CFLAGS) $< -o $@.tmp && mv $@.tmp $@

# One path whatever the build: always g++, so alt-build does not remake it.
$(VCAN_GUEST)/fp-stress: tests/vcan/fpstate/fp_stress.cpp
	@mkdir -p $(@D)
	@echo "  CXX   $@"
	$(Q)g++ -std=c++20 -O2 $(WARNINGS) -ffp-contract=off -pthread $< -o $@.tmp && mv $@.tmp $@

# The QEMU backend's Debian kernel and initramfs (downloaded with apt-get).
vcan-guest-qemu:
	@scripts/vcan-guest/qemu-kernel $(VCAN_GUEST)/qemu

# ---------------------------------------------------------------- compile rules
$(OBJ)/channel_b/%.o: channel_b/%.cpp
	@mkdir -p $(@D)
	@echo "  CXX_B $@"
	$(Q)$(CXX_B) $(CPPFLAGS) $(CXXFLAGS) $(EMBEDDED) -c $< -o $@

$(OBJ)/channel_a/%.o: channel_a/%.cpp
	@mkdir -p $(@D)
	@echo "  CXX_A $@"
	$(Q)$(CXX_A) $(CPPFLAGS) $(CXXFLAGS) $(EMBEDDED) -c $< -o $@

$(OBJ)/can_protocol/%.o: can_protocol/%.cpp
	@mkdir -p $(@D)
	@echo "  CXX_A $@"
	$(Q)$(CXX_A) $(CPPFLAGS) $(CXXFLAGS) $(EMBEDDED) -c $< -o $@

# hal is the platform layer: built like the firmware (no exceptions, no RTTI).
$(OBJ)/hal/%.o: hal/%.cpp
	@mkdir -p $(@D)
	@echo "  CXX_A $@"
	$(Q)$(CXX_A) $(CPPFLAGS) $(CXXFLAGS) $(EMBEDDED) -c $< -o $@

$(OBJ)/firmware/%.o: firmware/%.cpp
	@mkdir -p $(@D)
	@echo "  CXX_A $@"
	$(Q)$(CXX_A) $(CPPFLAGS) $(CXXFLAGS) $(EMBEDDED) -c $< -o $@

# The simulator is built like the firmware: KDL's and toml++'s headers are
# fine without exceptions and RTTI (toml++ then reports errors by value).
$(OBJ)/sim/%.o: sim/%.cpp
	@mkdir -p $(@D)
	@echo "  CXX_A $@"
	$(Q)$(CXX_A) $(CPPFLAGS) $(CXXFLAGS) $(EMBEDDED) -c $< -o $@

# Tests may use the full language; they link the same embedded objects.
$(OBJ)/tests/%.o: tests/%.cpp
	@mkdir -p $(@D)
	@echo "  CXX_A $@"
	$(Q)$(CXX_A) $(CPPFLAGS) $(CXXFLAGS) -c $< -o $@

$(LIB_CHANNEL_A): $(CHANNEL_A_OBJ)
$(LIB_CHANNEL_B): $(CHANNEL_B_OBJ)
$(LIB_FIRMWARE): $(FIRMWARE_OBJ)
$(LIB_CAN_PROTOCOL): $(CAN_PROTOCOL_OBJ)
$(LIB_HAL): $(HAL_OBJ)
$(LIB_TOOLS): $(TOOLS_OBJ)
$(LIB_SIM): $(SIM_OBJ)
$(PROJECT_LIBS) $(LIB_TOOLS) $(LIB_SIM):
	@mkdir -p $(@D)
	@echo "  AR    $@"
	$(Q)rm -f $@ && ar rcs $@ $^

.SECONDEXPANSION:
$(APPS): $(BIN)/%: $(OBJ)/firmware/app/$$(subst -,_,$$*).o $(LIB_TOOLS) $(PROJECT_LIBS)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)$(CXX_A) $(LDFLAGS) $< $(LIB_TOOLS) $(PROJECT_LIBS) $(LDLIBS) -o $@

$(SIM_APP): $(OBJ)/sim/app_main.o $(LIB_SIM) $(LIB_TOOLS) $(PROJECT_LIBS)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)$(CXX_A) $(LDFLAGS) $< $(LIB_SIM) $(LIB_TOOLS) $(PROJECT_LIBS) $(LDLIBS) $(SIM_LDLIBS) -o $@

# Every unit suite links libsim and KDL too (the sim suites need them).
$(TESTS): $(TESTBIN)/%: $(OBJ)/tests/unit/%.o $(TEST_SUPPORT_OBJ) $(LIB_SIM) $(LIB_TOOLS) $(PROJECT_LIBS)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)$(CXX_A) $(LDFLAGS) $< $(TEST_EXTRA_OBJ) $(TEST_SUPPORT_OBJ) $(LIB_SIM) $(LIB_TOOLS) $(PROJECT_LIBS) $(LDLIBS) $(SIM_LDLIBS) -lcmocka -o $@

# The flashed images' CTU CAN FD driver, on the host against a register block
# in memory (hal/target is otherwise built for the board only).
CTUCAN_HOST_OBJ := $(OBJ)/hal/target/ctucan_port.o
$(TESTBIN)/test_ctucan_port: $(CTUCAN_HOST_OBJ)
$(TESTBIN)/test_ctucan_port: TEST_EXTRA_OBJ := $(CTUCAN_HOST_OBJ)

# The Linux clock's failures, and a port's, through a wrapped clock_gettime.
$(TESTBIN)/test_linux_clock: LDFLAGS += -Wl,--wrap=clock_gettime
$(TESTBIN)/vcan/test_socketcan_clock: LDFLAGS += -Wl,--wrap=clock_gettime

$(VCAN_TESTS): $(TESTBIN)/vcan/%: $(OBJ)/tests/vcan/%.o $(TEST_SUPPORT_OBJ) $(LIB_TOOLS) $(PROJECT_LIBS)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)$(CXX_A) $(LDFLAGS) $< $(TEST_SUPPORT_OBJ) $(LIB_TOOLS) $(PROJECT_LIBS) $(LDLIBS) -lcmocka -o $@

$(TESTBIN)/vcan/shims/%.so: tests/vcan/shims/%.c
	@mkdir -p $(@D)
	@echo "  CC    $@"
	$(Q)gcc $(HOST_CFLAGS) -shared -fPIC $< -ldl -o $@.tmp && mv $@.tmp $@

-include $(shell find $(OBJ) -name '*.d' 2>/dev/null)

# Test tools and campaigns with rules of their own (each fragment documents
# its targets): the fault injector, the fuzz harnesses, the availability runs.
# The flashed build (firmware/target): its compilers and flags.
include firmware/target/toolchain.mk
# Its libraries: libccd's MPR, each image's portable code (`make target-libs`);
# the board (start-up, CAN controller, UART, timer); the two images.
include firmware/target/libs.mk
include firmware/target/board.mk
include firmware/target/images.mk

include $(wildcard tests/inject/inject.mk tests/fuzz/fuzz.mk tests/availability/availability.mk tests/faults/faults.mk tests/bench/bench.mk \
  sim/view/view.mk sim/view/web/web.mk tests/dbc/dbc.mk tests/mutants/mutants.mk)

# ---------------------------------------------------------------- entry points
deps:
	@scripts/deps

# `check` runs the suite on what is built; `test` installs what is missing first.
check: all
	@scripts/run-tests $(BUILD)

# The suite, then the build with the compilers swapped (warnings are errors
# with both g++ and clang++ on both channels).
test: deps
	@$(MAKE) --no-print-directory check
	@$(MAKE) --no-print-directory alt-build >/dev/null && echo "alt-build (channel A and firmware by clang++, channel B by g++): clean"

demo: deps
	@$(MAKE) --no-print-directory all
	@scripts/demo $(BUILD)

# ASan + UBSan, built by clang. The vcan suites run inside the user-mode-linux
# guest, where ASan cannot map its shadow memory: there they run from the
# normal build under valgrind instead (scripts/run-tests, VCAN_WRAP).
sanitize: deps
	@$(MAKE) --no-print-directory all
	@VCAN_BUILD=$(BUILD) VCAN_WRAP="valgrind -q --error-exitcode=99 --leak-check=full" \
	  $(MAKE) --no-print-directory BUILD=build/sanitize SAN=1 CXX_A=clang++ CXX_B=clang++ check

# The other compiler on each side, to keep both warning-free with -Werror.
alt-build:
	@$(MAKE) --no-print-directory BUILD=build/alt CXX_A=clang++ CXX_B=g++ all

FORMAT_SRC := $(shell git ls-files '*.cpp' '*.hpp' 2>/dev/null)

lint: deps
	@scripts/lint

format:
	@clang-format -i $(FORMAT_SRC)

clean:
	rm -rf build out
