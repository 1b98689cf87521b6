#!/usr/bin/env bash
# A channel whose clock cannot be read stops, torque off first: a read of
# the monotonic clock (the loop's time) or of the wall clock (the kernel's
# receive stamps are wall-clock) that fails while it runs makes channel A
# send its torque-off half (the "stop" event says "sto_sent"), log a
# "fault" event "clock" and exit 3; a monotonic clock that cannot be read at
# start-up makes it refuse to start (exit 2, no "start" event). The reads
# are made to fail by a preloaded shim (tests/vcan/shims/clock_fail.c).
# Runs inside scripts/with-vcan, from the repository root:
#   scripts/with-vcan bash tests/vcan/clock_failure.sh BUILD_DIR
# Ends with "clock_failure.sh: N passed, M failed"; exit status 0 only if M = 0.
set -uo pipefail
build=${1:-build}
config=${E2E_CONFIG:-config/ga_ol.toml}
shim=$build/tests/vcan/shims/clock_fail.so
tmp=$(mktemp -d)
peer=
trap '[ -n "$peer" ] && kill -9 "$peer" 2>/dev/null; rm -rf "$tmp"' EXIT
passed=0
failed=0
if [ ! -f "$shim" ]; then
  echo "clock_failure.sh: $shim is not built (make all)"
  exit 1
fi

# run_a NAME CLOCK AFTER_MS: channel A with CLOCK's reads failing from
# AFTER_MS on; waits up to 10 s for it to exit. Sets rc.
run_a() {
  CLOCK_FAIL=$2 CLOCK_FAIL_AFTER_MS=$3 LD_PRELOAD=$(realpath "$shim") \
    "$build/bin/plc" --channel a --config "$config" --field vcan0 --link vcan1 \
    --events "$tmp/$1.jsonl" 2>"$tmp/$1.err" &
  local pid=$!
  for _ in $(seq 200); do kill -0 "$pid" 2>/dev/null || break; sleep 0.05; done
  kill -9 "$pid" 2>/dev/null
  wait "$pid"
  rc=$?
}

# expect_stop NAME WHAT: exit 3, torque off sent, the clock fault logged.
expect_stop() {
  local events=$tmp/$1.jsonl
  local started stop fault said
  started=$(grep -c '"event":"start"' "$events")
  stop=$(grep -c '"event":"stop".*"sto_sent"' "$events")
  fault=$(grep -c '"event":"fault".*"check":"clock"' "$events")
  said=$(grep -c 'clock cannot be read.*torque off sent' "$tmp/$1.err")
  if [ "$rc" -eq 3 ] && [ "$started" -eq 1 ] && [ "$stop" -eq 1 ] && [ "$fault" -eq 1 ] &&
    [ "$said" -eq 1 ]; then
    echo "  $2: exit 3, torque-off half sent, clock fault logged"
    passed=$((passed + 1))
  else
    echo "  $2: exit status $rc, $started start, $stop stop event(s) with sto_sent," \
      "$fault clock fault(s), $said stderr line(s)"
    sed 's/^/    /' "$tmp/$1.err"
    failed=$((failed + 1))
  fi
}

run_a monotonic monotonic 1500
expect_stop monotonic "the monotonic clock failing while channel A runs alone"

# The wall clock is read only when frames come in: channel B's link verdicts.
"$build/bin/plc" --channel b --config "$config" --field vcan0 --link vcan1 2>"$tmp/b.err" &
peer=$!
# The port reads it with the first frame and then every 256 frames (the
# offset of the kernel's stamps): failing from the start, it fails at that
# first frame, after the start.
run_a realtime realtime 0
kill -TERM "$peer" 2>/dev/null
wait "$peer" 2>/dev/null
peer=
expect_stop realtime "the wall clock failing at the first verdict channel B sends channel A"

run_a at_start monotonic 0
started=$(grep -c '"event":"start"' "$tmp/at_start.jsonl")
said=$(grep -c 'cannot read the monotonic clock' "$tmp/at_start.err")
if [ "$rc" -eq 2 ] && [ "$started" -eq 0 ] && [ "$said" -eq 1 ]; then
  echo "  the monotonic clock failing from the start: exit 2, refused to start"
  passed=$((passed + 1))
else
  echo "  the monotonic clock failing from the start: exit status $rc, $started start event(s)," \
    "$said stderr line(s)"
  sed 's/^/    /' "$tmp/at_start.err"
  failed=$((failed + 1))
fi

echo "clock_failure.sh: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
