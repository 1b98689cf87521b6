#!/usr/bin/env bash
# Three mutants of the campaign (tests/mutants/catalogue.py, SHORT), to keep
# its machinery honest in `make test`: one killed by a CMocka unit suite
# (test_voter), one by a command-line check (plc_limits.sh), one by the
# cycle engine's suite (test_engine). Each must be KILLED, naming what killed
# it; a mutant that survives, or a runner that cannot apply its edit, fails.
# Run from the repository root:
#   bash tests/cli/mutants_short.sh [BUILD_DIR]      (BUILD_DIR unused)
# The mutants are built from the normal build, build/ (MUTANTS_BUILD), whatever
# build the suite runs on: a scratch copy is rebuilt with the Makefile's
# default flags, which the sanitizer and alt builds do not use.
# Ends with "mutants_short.sh: N passed, M failed"; exit 0 only if M = 0.
set -uo pipefail

build=${MUTANTS_BUILD:-build}
if [ ! -f tests/mutants/catalogue.py ]; then
  echo "mutants_short.sh: run from the repository root" >&2
  exit 2
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# shellcheck source=tests/cli/lib.bash
source "$(dirname "$0")/lib.bash"

short=$(cd tests/mutants && python3 -c 'import catalogue; print(",".join(catalogue.SHORT))')
# The control run is left out: the suite runs these suites unmutated anyway.
MUTANTS=$short tests/mutants/run --build "$build" --report "$tmp/mutants.md" --no-control \
  >"$tmp/out" 2>&1
status=$?
sed 's/^/  /' "$tmp/out"
for item in ${short//,/ }; do
  name=${item%%:*}
  if grep -qE "^KILLED +$name " "$tmp/out"; then
    pass
  else
    fail "$name was not killed" "$tmp/out"
  fi
done
if [ $status -eq 0 ]; then pass; else fail "tests/mutants/run exited $status"; fi

# A catalogue entry whose original text is not in its file stops the runner
# before it starts (exit 2): a refactoring must not make the campaign test nothing.
mkdir -p "$tmp/cat"
cat >"$tmp/cat/catalogue.py" <<'PY'
from dataclasses import dataclass, field
@dataclass(frozen=True)
class Mutant:
    name: str
    rule: str
    file: str
    original: str
    replacement: str
    suites: tuple
    equivalent: str = ""
    more: tuple = field(default_factory=tuple)
MUTANTS = [Mutant("moved", "r", "firmware/voter/voter.cpp", "text that is not there", "x", ("test_voter",))]
SHORT = ()
PY
if MUTANTS_CATALOGUE_DIR="$tmp/cat" tests/mutants/run --build "$build" --report "$tmp/x.md" \
  >"$tmp/out" 2>&1; then
  fail "a catalogue with a missing original text was run" "$tmp/out"
elif ! grep -q "moved: the original text occurs 0 times" "$tmp/out"; then
  fail "the refusal does not name the mutant and its text" "$tmp/out"
else
  pass
fi

summary mutants_short.sh
