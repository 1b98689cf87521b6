#!/usr/bin/env bash
# The short availability campaign (false, missed and late trips), run from the repository root:
#   bash tests/cli/availability_short.sh [BUILD_DIR]      (default: build)
#
#  - 60 simulated seconds of nominal walk-through (virtual time, shipped cell,
#    4 ms): the PLC never trips and the simulator's truth passes;
#  - 50 nominal and 50 violating randomized runs (virtual time, fixed seed):
#    no false trip, no missed trip, no late trip
#    (tests/availability/availability.py --short; `make availability` runs the
#    long campaign: 24 simulated hours, 1000 + 1000 runs, 600 s on vcan);
#  - reproducible: a run's scenario is the same when drawn twice, and the
#    simulator gives the same two lines for it twice.
# Ends with "availability_short.sh: N passed, M failed"; exit status 0 only if M = 0.
set -uo pipefail
export PYTHONDONTWRITEBYTECODE=1

build=${1:-build}
script=tests/availability/availability.py
if [ ! -f "$script" ] || [ ! -f config/ga_ol.toml ]; then
  echo "availability_short.sh: run from the repository root" >&2
  exit 2
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# shellcheck source=tests/cli/lib.bash
source "$(dirname "$0")/lib.bash"

if [ ! -x "$build/bin/sim" ]; then
  fail "$build/bin/sim not found (make all)"
  summary availability_short.sh
  exit 1
fi

echo "short campaign: 60 s walk-through, 50 nominal + 50 violating randomized runs"
python3 "$script" --short --build "$build" --out "$tmp/out" >"$tmp/log" 2>&1
rc=$?
grep -E '^(== |  -> |  nominal runs|  violating runs|  rejected|  PROBLEM)' "$tmp/log"
for part in walkthrough random; do
  if grep -qx "check: $part: PASS" "$tmp/log"; then
    pass
  else
    fail "$part: no PASS (exit $rc)" "$tmp/log"
  fi
done
if [ "$rc" -eq 0 ] && [ -s "$tmp/out/availability.md" ] && [ -s "$tmp/out/availability_runs.csv" ]; then
  pass
else
  fail "exit status $rc, or no report / runs table" "$tmp/log"
fi

echo "reproducibility: violating:3 drawn twice, run twice"
python3 "$script" --show violating:3 >"$tmp/v3a.toml" 2>&1
python3 "$script" --show violating:3 >"$tmp/v3b.toml" 2>&1
if [ -s "$tmp/v3a.toml" ] && cmp -s "$tmp/v3a.toml" "$tmp/v3b.toml"; then
  pass
else
  fail "the scenario of violating:3 differs between two draws" "$tmp/v3b.toml"
fi
"$build/bin/sim" --fast --truth --scenario "$tmp/v3a.toml" >"$tmp/r1" 2>&1
"$build/bin/sim" --fast --truth --scenario "$tmp/v3a.toml" >"$tmp/r2" 2>&1
if grep -q ' -> PASS' "$tmp/r1" && cmp -s "$tmp/r1" "$tmp/r2"; then
  pass
else
  fail "violating:3: not the expected trip, or not the same twice" "$tmp/r1"
fi

summary availability_short.sh
