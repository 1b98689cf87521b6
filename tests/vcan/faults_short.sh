#!/usr/bin/env bash
# The short fault-injection campaign in make test: eight cases of
# tests/faults/cases.tsv (one per kind of place and cause: a corrupted and a
# forged encoder pair, a lost link verdict, a corrupted STO frame at the
# drive, a killed channel, a frozen encoder, error frames, a frame replayed by
# cansend) on vcan, judged like make faults. Runs inside scripts/with-vcan,
# at E2E_PERIOD_MS (20 in the guest; "cell" as written).
set -uo pipefail
build=${1:-build}
period=${E2E_PERIOD_MS:-cell}
cases=(enc_corruption enc_insertion link_loss sto_corruption ch_killed encf_frozen
  bus_error_frames tp_cansend_replay)
if [ "$period" = cell ]; then t_ms=4; sct_ms=10; else t_ms=$period; sct_ms=$((period * 5 / 2)); fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
tests/faults/run-cases "$build" "$tmp" "$period" tests/faults/cases.tsv "${cases[@]}" >/dev/null
# A void run (torque not on when the fault came: a false trip before it) says
# nothing about detection: run it again, at most twice, visibly.
for attempt in 1 2; do
  python3 tests/faults/analyze.py "$tmp" tests/faults/cases.tsv "$t_ms" "$sct_ms" \
    --void "$tmp/void" "${cases[@]}" >/dev/null
  mapfile -t again <"$tmp/void"
  [ ${#again[@]} -eq 0 ] && break
  echo "[ RETRY    ] void runs (torque was not on when the fault came): ${again[*]}"
  tests/faults/run-cases "$build" "$tmp" "$period" tests/faults/cases.tsv "${again[@]}" >/dev/null
done
if python3 tests/faults/analyze.py "$tmp" tests/faults/cases.tsv "$t_ms" "$sct_ms" "${cases[@]}"; then
  echo "faults_short.sh: ${#cases[@]} passed, 0 failed"
else
  echo "faults_short.sh: 0 passed, 1 failed"
  exit 1
fi
