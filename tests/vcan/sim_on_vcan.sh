#!/usr/bin/env bash
# The simulator against both PLC channel processes on vcan, in real time:
# the nominal spraying strokes (no trip) and the TCP over-speed (trip on
# tcp_speed, standstill within 0.35 s). Runs inside scripts/with-vcan, on the
# scenarios' cells re-timed to E2E_PERIOD_MS (20 in the guest, see
# scripts/run-tests; "cell" runs them as written).
set -uo pipefail
build=${1:-build}
period=${E2E_PERIOD_MS:-cell}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
scripts/demo-vcan "$build" "$tmp" "$period" sim/scenarios/nominal_strokes.toml sim/scenarios/tcp_overspeed.toml
if python3 scripts/demo_table.py "$tmp"/*.txt; then
  echo "sim_on_vcan.sh: 1 passed, 0 failed"
else
  echo "sim_on_vcan.sh: 0 passed, 1 failed"
  exit 1
fi
