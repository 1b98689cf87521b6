# Availability evidence (false, missed and late trips), included by the Makefile.
#
#   make availability   24 simulated hours of nominal walk-through (virtual time,
#                       shipped cell, 4 ms: 21.6 million cycles, as 24 runs of an
#                       hour, two at a time; its wall time reported), 1000 nominal and 1000
#                       violating randomized runs (virtual time, seeded), and 600 s
#                       of nominal walk-through in real time on vcan against both PLC
#                       processes (scripts/with-vcan, cell re-timed to 20 ms); prints
#                       the report and writes it to out/availability.md (every run in
#                       out/availability_runs.csv); exits non-zero on any false,
#                       missed or late trip. About 20 minutes on a quiet 2-CPU host:
#                       the 24 hours about 6 (estimated; 16 measured under load), the vcan part 11.
#
# AVAILABILITY_ARGS passes options to tests/availability/availability.py, e.g.
#   make availability AVAILABILITY_ARGS="--vcan 0"           (virtual time only)
#   make availability AVAILABILITY_ARGS="--nominal 0 --violating 0 --vcan 0"  (the 24 hours alone)
#   make availability AVAILABILITY_ARGS="--walk 3600"        (one simulated hour)
#   make availability AVAILABILITY_ARGS="--seed other --nominal 5000"
# The short version runs in `make test`: tests/cli/availability_short.sh.

.PHONY: availability

AVAILABILITY_ARGS ?=

availability: deps
	@$(MAKE) --no-print-directory all
	@python3 tests/availability/availability.py --build $(BUILD) --out out $(AVAILABILITY_ARGS)
