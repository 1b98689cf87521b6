#!/usr/bin/env bash
# The short fault-injection campaign in make test: eight cases of
# tests/faults/cases.tsv (one per kind of place and cause: a corrupted and a
# forged encoder pair, a lost link verdict, a corrupted STO frame at the
# drive, a killed channel, a frozen encoder, error frames, a frame replayed by
# cansend) on vcan, run and judged by tests/faults/campaign itself (void runs
# re-run the same way). Runs inside scripts/with-vcan (which the campaign's
# own with-vcan call then finds up), at E2E_PERIOD_MS (20 in the guest;
# "cell" runs the cells as written).
set -uo pipefail
build=${1:-build}
cases=enc_corruption,enc_insertion,link_loss,sto_corruption,ch_killed,encf_frozen,bus_error_frames,tp_cansend_replay
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if FAULTS_CASES=$cases FAULTS_PERIOD=${E2E_PERIOD_MS:-cell} tests/faults/campaign "$build" "$tmp" |
  grep -v '^  ran '; [ "${PIPESTATUS[0]}" -eq 0 ]; then
  echo "faults_short.sh: 8 passed, 0 failed"
else
  echo "faults_short.sh: 0 passed, 1 failed"
  exit 1
fi
