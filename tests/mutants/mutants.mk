# The mutation campaign of the safety rules, included by the Makefile.
#
#   make mutants   every mutant of tests/mutants/catalogue.py: each applied to a
#                  scratch copy of the tree and its built objects
#                  ($(BUILD)/mutants/NAME), built with -j1, run against the fast
#                  suites it concerns, two mutants at a time; prints KILLED (by
#                  which test), SURVIVED or EQUIVALENT (with its reason) per
#                  mutant, the score and the wall time, and writes them to
#                  out/mutants.md; exits non-zero when any mutant survives.
#
# MUTANTS=name1,name2 runs a subset (name:cli/x.sh: against that suite only);
# MUTANTS_ARGS passes options to tests/mutants/run (--jobs 1, --no-control).
# Three mutants run in `make test`: tests/cli/mutants_short.sh.

.PHONY: mutants

MUTANTS_ARGS ?=

mutants:
	@tests/mutants/run --build $(BUILD) $(MUTANTS_ARGS)
