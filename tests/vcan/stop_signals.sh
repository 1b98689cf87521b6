#!/usr/bin/env bash
# Each stop signal ends a channel process the orderly way: SIGINT, SIGTERM,
# SIGHUP and SIGQUIT each make channel A send its torque-off half (the event
# log's "stop" event says "sto_sent"), write its exit's health records and
# exit 0; its event log, a regular file, is written by a plc-log writer
# process of its own, which the signal (sent to the process group, as a
# terminal sends ^C) does not stop: it ends once it has written everything.
# A signal that killed the process instead (status 128 + N) would
# leave torque off to the peer's deadline and the drive's SCT alone. Runs
# inside scripts/with-vcan, from the repository root:
#   scripts/with-vcan bash tests/vcan/stop_signals.sh BUILD_DIR
# Ends with "stop_signals.sh: N passed, M failed"; exit status 0 only if M = 0.
set -uo pipefail
build=${1:-build}
config=${E2E_CONFIG:-config/ga_ol.toml}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
passed=0
failed=0
for sig in INT TERM HUP QUIT; do
  events=$tmp/$sig.jsonl
  # A group of its own, signalled as a terminal's ^C signals one: the
  # channel and its log's writer alike.
  setsid "$build/bin/plc" --channel a --config "$config" --field vcan0 --link vcan1 \
    --events "$events" 2>"$tmp/$sig.err" &
  pid=$!
  if ! scripts/wait-started 20 "$events"; then
    echo "  SIG$sig: channel A did not start"
    sed 's/^/    /' "$tmp/$sig.err"
    kill -9 "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
    failed=$((failed + 1))
    continue
  fi
  # The event log is a regular file: its writer is a process of its own.
  writers=$(pgrep -P "$pid" -x plc-log | wc -l)
  kill "-$sig" -- "-$pid"
  for _ in $(seq 40); do kill -0 "$pid" 2>/dev/null || break; sleep 0.05; done
  kill -9 "$pid" 2>/dev/null
  wait "$pid"
  rc=$?
  # The writer ignores the signal and ends with its pipe, once it wrote all.
  for _ in $(seq 40); do pgrep -g "$pid" -x plc-log >/dev/null || break; sleep 0.05; done
  left=$(pgrep -g "$pid" -x plc-log | wc -l)
  stop=$(grep -c '"event":"stop".*"sto_sent"' "$events")
  health=$(grep -c 'syscalls_per_cycle' "$events")
  if [ "$rc" -eq 0 ] && [ "$stop" -eq 1 ] && [ "$health" -ge 1 ] && [ "$writers" -eq 1 ] &&
    [ "$left" -eq 0 ]; then
    echo "  SIG$sig to its group: exit 0, torque-off half sent, health records written" \
      "(by its plc-log writer, ended with it)"
    passed=$((passed + 1))
  else
    echo "  SIG$sig: exit status $rc, $stop stop event(s) with sto_sent, $health health record(s)," \
      "$writers plc-log writer(s), $left left after the exit"
    sed 's/^/    /' "$tmp/$sig.err"
    failed=$((failed + 1))
  fi
done
echo "stop_signals.sh: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
