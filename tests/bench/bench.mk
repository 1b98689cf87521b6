# Benchmarks (issue 8), included by the top-level Makefile.
#
#   make bench        build build/bench/bench_channels and build/bench/worst_case
#                     and run them: per-stage timings of both channels with KDL
#                     and FCL as peers on the same states, then the worst-case
#                     harness (pinned, mlockall, >= 1,000,000 cycles per
#                     channel) with allocations per cycle and state sizes.
#   make bench-build  only build them.
#
# Not part of `make all`: the benchmarks need Google Benchmark and FCL, and
# `make test` must not wait for them. Objects come from the generic
# $(OBJ)/tests/%.o rule ($(CXX_A), $(CXXFLAGS): -O2).

BENCH_DIR := $(BUILD)/bench
BENCH_SUPPORT_OBJ := $(OBJ)/tests/bench/bench_pool.o
BENCH_BINS := $(BENCH_DIR)/bench_channels $(BENCH_DIR)/worst_case

.PHONY: bench-build

$(BENCH_DIR)/bench_channels: $(OBJ)/tests/bench/bench_channels.o $(BENCH_SUPPORT_OBJ) $(TEST_SUPPORT_OBJ) $(PROJECT_LIBS)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)$(CXX_A) $(LDFLAGS) $< $(BENCH_SUPPORT_OBJ) $(TEST_SUPPORT_OBJ) $(PROJECT_LIBS) $(LDLIBS) \
	  -lorocos-kdl -lfcl -lbenchmark -lpthread -o $@

$(BENCH_DIR)/worst_case: $(OBJ)/tests/bench/worst_case.o $(BENCH_SUPPORT_OBJ) $(TEST_SUPPORT_OBJ) $(PROJECT_LIBS)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)$(CXX_A) $(LDFLAGS) $< $(BENCH_SUPPORT_OBJ) $(TEST_SUPPORT_OBJ) $(PROJECT_LIBS) $(LDLIBS) -o $@

bench-build: $(BENCH_BINS)

bench: deps
	@$(MAKE) --no-print-directory bench-build
	@echo "== bench_channels (CXX_A=$(CXX_A), CXXFLAGS=$(CXXFLAGS))"
	@$(BENCH_DIR)/bench_channels --benchmark_counters_tabular=true
	@echo "== worst_case"
	@$(BENCH_DIR)/worst_case
