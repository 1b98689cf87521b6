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
count=8
if [ "${PLC_FLASHED:-0}" = 1 ]; then
  # Against the flashed pair, error frames are not a fault the emulated board
  # can see: a SocketCAN error frame is the kernel's report of a bus error,
  # QEMU's bridge hands it to the CTU CAN FD model as a frame, and the model
  # keeps no error counters or fault state (a real controller counts the bus
  # error, and the driver reports it to the engine as a doubt).
  cases=${cases/,bus_error_frames/}
  count=7
  echo "faults_short.sh: flashed pair: bus_error_frames left out (the emulated controller has no bus errors)"
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if FAULTS_CASES=$cases FAULTS_PERIOD=${E2E_PERIOD_MS:-cell} tests/faults/campaign "$build" "$tmp" |
  grep -v '^  ran '; [ "${PIPESTATUS[0]}" -eq 0 ]; then
  echo "faults_short.sh: $count passed, 0 failed"
else
  echo "faults_short.sh: 0 passed, 1 failed"
  exit 1
fi
