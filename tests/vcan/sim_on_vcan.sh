#!/usr/bin/env bash
# The simulator against both PLC channel processes on vcan, in real time:
# the nominal spraying strokes (no trip) and the TCP over-speed (trip on
# tcp_speed, standstill within 0.35 s). Runs inside scripts/with-vcan, on the
# scenarios' cells re-timed to E2E_PERIOD_MS (20 in the guest, see
# scripts/run-tests; "cell" runs them as written). A failed run leaves its
# work directory (bus logs, event logs, the sim's summaries) in
# BUILD/tests/vcan/sim_on_vcan.failed for a look; a passed run removes it.
set -uo pipefail
build=${1:-build}
period=${E2E_PERIOD_MS:-cell}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
kept=$build/tests/vcan/sim_on_vcan.failed
rm -rf "$kept"
scripts/demo-vcan "$build" "$tmp" "$period" sim/scenarios/nominal_strokes.toml sim/scenarios/tcp_overspeed.toml
if python3 scripts/demo_table.py "$tmp"/*.txt; then
  echo "sim_on_vcan.sh: 1 passed, 0 failed"
else
  mkdir -p "$(dirname "$kept")" && cp -r "$tmp" "$kept" && echo "sim_on_vcan.sh: its work kept in $kept"
  echo "sim_on_vcan.sh: 0 passed, 1 failed"
  exit 1
fi
