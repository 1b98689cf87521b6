# Fuzz harnesses, included by the top-level Makefile.
#
#   make fuzz                 build the libFuzzer harnesses into build/fuzz/ and
#                             run each for FUZZ_SECONDS (default 30) from its
#                             seed corpus tests/fuzz/corpus/<harness>/; new
#                             corpus entries go to build/fuzz/corpus/<harness>/,
#                             reproducers to build/fuzz/artifacts/<harness>/.
#                             Fails on any crash, hang (-timeout=2), leak,
#                             out-of-memory (-rss_limit_mb=2048) or sanitizer
#                             report. One line per harness and a summary.
#   make fuzz FUZZ_SECONDS=300
#   make fuzz-build           only build them.
#   make all (and so make test) also builds $(BUILD)/tests/fuzz/replay_<harness>:
#                             the same harnesses with a plain main() by
#                             $(CXX_A), which tests/cli/fuzz_corpus.sh runs over
#                             the committed corpus.
#
# The libFuzzer build is its own: clang++, every object (project sources too)
# instrumented with -fsanitize=fuzzer-no-link,address,undefined; vptr checks
# off because the embedded code has no RTTI; UBSan does not recover, so any
# report is a crash that libFuzzer saves. Only the project sources the
# harnesses need are compiled (can_protocol, the candump log of firmware/tools,
# the cell loader).

FUZZ_DIR := build/fuzz
FUZZ_SECONDS ?= 30
FUZZ_CXX := clang++
FUZZ_HARNESSES := srdo link config bus_log

FUZZ_SANITIZE := -fsanitize=address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all \
                 -fno-omit-frame-pointer
FUZZ_CXXFLAGS := -std=c++20 -O1 -g $(WARNINGS) $(FUZZ_SANITIZE) -fsanitize=fuzzer-no-link
FUZZ_PROJECT_SRC := $(wildcard can_protocol/*.cpp firmware/tools/bus_log_*.cpp firmware/config/*.cpp)
FUZZ_PROJECT_OBJ := $(patsubst %.cpp,$(FUZZ_DIR)/obj/%.o,$(FUZZ_PROJECT_SRC))
FUZZ_PROJECT_LIB := $(FUZZ_DIR)/lib/libfuzz_project.a
FUZZ_BINS := $(patsubst %,$(FUZZ_DIR)/bin/fuzz_%,$(FUZZ_HARNESSES))

.PHONY: fuzz fuzz-build

fuzz: deps
	@$(MAKE) --no-print-directory fuzz-build
	@bash tests/fuzz/run_fuzz.sh $(FUZZ_DIR) $(FUZZ_SECONDS) $(FUZZ_HARNESSES)

fuzz-build: $(FUZZ_BINS)

# The project's code as the firmware builds it (no exceptions, no RTTI).
# Every object also depends on this file: a change of flags rebuilds them.
$(FUZZ_DIR)/obj/can_protocol/%.o: can_protocol/%.cpp tests/fuzz/fuzz.mk
	@mkdir -p $(@D)
	@echo "  FUZZ  $@"
	$(Q)$(FUZZ_CXX) $(CPPFLAGS) $(FUZZ_CXXFLAGS) $(EMBEDDED) -c $< -o $@

$(FUZZ_DIR)/obj/firmware/%.o: firmware/%.cpp tests/fuzz/fuzz.mk
	@mkdir -p $(@D)
	@echo "  FUZZ  $@"
	$(Q)$(FUZZ_CXX) $(CPPFLAGS) $(FUZZ_CXXFLAGS) $(EMBEDDED) -c $< -o $@

# The harnesses are test code: the full language.
$(FUZZ_DIR)/obj/tests/fuzz/%.o: tests/fuzz/%.cpp tests/fuzz/fuzz.mk
	@mkdir -p $(@D)
	@echo "  FUZZ  $@"
	$(Q)$(FUZZ_CXX) $(CPPFLAGS) $(FUZZ_CXXFLAGS) -c $< -o $@

$(FUZZ_PROJECT_LIB): $(FUZZ_PROJECT_OBJ)
	@mkdir -p $(@D)
	@echo "  AR    $@"
	$(Q)rm -f $@ && ar rcs $@ $^

$(FUZZ_BINS): $(FUZZ_DIR)/bin/fuzz_%: $(FUZZ_DIR)/obj/tests/fuzz/fuzz_%.o $(FUZZ_PROJECT_LIB)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)$(FUZZ_CXX) $(FUZZ_SANITIZE) -fsanitize=fuzzer $< $(FUZZ_PROJECT_LIB) -o $@

-include $(shell find $(FUZZ_DIR)/obj -name '*.d' 2>/dev/null)

# ---------------------------------------------------------------- corpus replay
# The same harnesses, linked with replay_main.cpp instead of libFuzzer, in the
# normal build (objects by the tests' rule above: $(CXX_A), $(CXXFLAGS)).
FUZZ_REPLAY := $(patsubst %,$(TESTBIN)/fuzz/replay_%,$(FUZZ_HARNESSES))

all: $(FUZZ_REPLAY)

$(FUZZ_REPLAY): $(TESTBIN)/fuzz/replay_%: $(OBJ)/tests/fuzz/fuzz_%.o $(OBJ)/tests/fuzz/replay_main.o $(LIB_TOOLS) $(PROJECT_LIBS)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)$(CXX_A) $(LDFLAGS) $< $(OBJ)/tests/fuzz/replay_main.o $(LIB_TOOLS) $(PROJECT_LIBS) $(LDLIBS) -o $@
