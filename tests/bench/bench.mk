# Benchmarks, included by the top-level Makefile.
#
#   make bench        build build/bench/bench_channels and build/bench/worst_case
#                     and run them: per-stage timings of both channels with KDL
#                     and FCL as peers on the same states, then the worst-case
#                     harness (pinned, mlockall, >= 1,000,000 cycles per
#                     channel) with allocations per cycle and state sizes,
#                     then bench-e2e (below).
#   make bench-build  only build them (and build/bench/e2e_reaction and
#                     build/bench/e2e_echo).
#   make bench-e2e    build `all`, build/bench/e2e_reaction and
#                     build/bench/e2e_echo and run the end-to-end reaction
#                     benchmark on vcan inside scripts/with-vcan
#                     (tests/bench/e2e_reaction.sh; results in out/bench-e2e):
#                     first its floor (e2e_echo answers each cycle's last
#                     frame with one frame, `e2e_reaction --floor`,
#                     E2E_FLOOR_TRIPS trips, default E2E_BENCH_TRIPS; in
#                     out/bench-e2e/floor), then both PLC processes (E2E_PLC,
#                     default build/bin/plc) and the drives/handle player,
#                     E2E_BENCH_TRIPS trips (default 1000); the summary gives
#                     the reaction over the floor (p50 and p99). E2E_STRACE=1
#                     adds a short run per channel under strace -c
#                     (E2E_STRACE_TRIPS trips, default 100): syscalls per cycle.
#                     E2E_BENCH_PERIOD: the cycle the cell is re-timed to, in
#                     ms (default 20, for the user-mode-linux guest), or
#                     `cell` for the cell's own 4 ms on a host with native vcan.
#                     `make bench` runs it last.
#   make bench-e2e-baseline BASELINE=REV
#                     before and after on one machine: builds the plc of
#                     git revision REV from its own tree under
#                     build/baseline/REV, then in one guest runs bench-e2e
#                     for that plc (out/bench-e2e-baseline) and for this
#                     build's (out/bench-e2e), each with its floor, and prints
#                     both side by side with the new/old ratios.
#
# Not part of `make all`: the benchmarks need Google Benchmark and FCL, and
# `make test` must not wait for them. Objects come from the generic
# $(OBJ)/tests/%.o rule ($(CXX_A), $(CXXFLAGS): -O2).

BENCH_DIR := $(BUILD)/bench
BENCH_SUPPORT_OBJ := $(OBJ)/tests/bench/bench_pool.o
BENCH_E2E_BINS := $(BENCH_DIR)/e2e_reaction $(BENCH_DIR)/e2e_echo
BENCH_BINS := $(BENCH_DIR)/bench_channels $(BENCH_DIR)/worst_case $(BENCH_E2E_BINS)

.PHONY: bench-build bench-e2e bench-e2e-flashed bench-e2e-baseline

$(BENCH_DIR)/bench_channels: $(OBJ)/tests/bench/bench_channels.o $(BENCH_SUPPORT_OBJ) $(TEST_SUPPORT_OBJ) $(PROJECT_LIBS)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)$(CXX_A) $(LDFLAGS) $< $(BENCH_SUPPORT_OBJ) $(TEST_SUPPORT_OBJ) $(PROJECT_LIBS) $(LDLIBS) \
	  -lorocos-kdl -lfcl -lbenchmark -lpthread -o $@

$(BENCH_DIR)/worst_case: $(OBJ)/tests/bench/worst_case.o $(BENCH_SUPPORT_OBJ) $(TEST_SUPPORT_OBJ) $(PROJECT_LIBS)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)$(CXX_A) $(LDFLAGS) $< $(BENCH_SUPPORT_OBJ) $(TEST_SUPPORT_OBJ) $(PROJECT_LIBS) $(LDLIBS) -o $@

# The end-to-end player: no Google Benchmark, only the project's libraries.
$(BENCH_DIR)/e2e_reaction: $(OBJ)/tests/bench/e2e_reaction.o $(PROJECT_LIBS)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)$(CXX_A) $(LDFLAGS) $< $(PROJECT_LIBS) $(LDLIBS) -o $@

# The floor's echo: hal's SocketCanPort, as the PLC opens the bus.
$(BENCH_DIR)/e2e_echo: $(OBJ)/tests/bench/e2e_echo.o $(PROJECT_LIBS)
	@mkdir -p $(@D)
	@echo "  LD    $@"
	$(Q)$(CXX_A) $(LDFLAGS) $< $(PROJECT_LIBS) $(LDLIBS) -o $@

bench-build: $(BENCH_BINS)

# The guest boots in ~3 s; 1000 trips at 20 ms (about 6 cycles each) take
# about 2 minutes.
bench-e2e: deps
	@$(MAKE) --no-print-directory all $(BENCH_E2E_BINS)
	@echo "== e2e_reaction (vcan, E2E_BENCH_PERIOD=$${E2E_BENCH_PERIOD:-20})"
	@WITH_VCAN_TIMEOUT=$${WITH_VCAN_TIMEOUT:-900} \
	  scripts/with-vcan bash tests/bench/e2e_reaction.sh $(BUILD) out/bench-e2e

bench: deps
	@$(MAKE) --no-print-directory bench-build
	@echo "== bench_channels (CXX_A=$(CXX_A), CXXFLAGS=$(CXXFLAGS))"
	@$(BENCH_DIR)/bench_channels --benchmark_counters_tabular=true
	@echo "== worst_case"
	@$(BENCH_DIR)/worst_case
	@$(MAKE) --no-print-directory bench-e2e

# The same reaction for the Linux pair and the flashed pair, one after the
# other in one guest (E2E_BENCH_TRIPS each, default 1000): out/bench-e2e-linux,
# out/bench-e2e-flashed. Not part of `make bench`.
bench-e2e-flashed: deps
	@$(MAKE) --no-print-directory all $(BENCH_E2E_BINS)
	@WITH_VCAN_TIMEOUT=$${WITH_VCAN_TIMEOUT:-1800} WITH_VCAN_MEM=$${WITH_VCAN_MEM:-768M} \
	  scripts/with-vcan bash -c 'bash tests/bench/e2e_reaction.sh $(BUILD) out/bench-e2e-linux; \
	    a=$$?; PLC_FLASHED=1 bash tests/bench/e2e_reaction.sh $(BUILD) out/bench-e2e-flashed; \
	    b=$$?; exit $$(( a != 0 ? a : b ))'

# Before and after on one machine: the plc of BASELINE (a commit, branch or
# tag) built from its own tree under build/baseline/BASELINE
# (tests/bench/baseline_build.sh), then in ONE guest e2e_reaction.sh for it
# (out/bench-e2e-baseline) and for this build (out/bench-e2e), each with its
# floor, and the table side by side (tests/bench/e2e_baseline.sh). The
# player and the echo are this build's for both. Not part of `make bench`.
bench-e2e-baseline: deps
	@if [ -z "$(BASELINE)" ]; then echo "usage: make bench-e2e-baseline BASELINE=REV" >&2; exit 2; fi
	@$(MAKE) --no-print-directory all $(BENCH_E2E_BINS)
	+@set -o pipefail; old=$$(MAKE="$(MAKE)" bash tests/bench/baseline_build.sh "$(BASELINE)" | tail -n 1) && \
	  new=$$(git rev-parse --short HEAD)$$(git diff --quiet HEAD -- . 2>/dev/null || echo -dirty) && \
	  echo "== e2e_reaction, baseline $(BASELINE) and $$new (vcan, E2E_BENCH_PERIOD=$${E2E_BENCH_PERIOD:-20})" && \
	  WITH_VCAN_TIMEOUT=$${WITH_VCAN_TIMEOUT:-1800} \
	  scripts/with-vcan bash tests/bench/e2e_baseline.sh $(BUILD) "$$old" "$(BASELINE)" "$$new"
