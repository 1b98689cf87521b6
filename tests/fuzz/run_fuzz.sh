#!/usr/bin/env bash
# Run libFuzzer harnesses for a bounded time each (make fuzz):
#   tests/fuzz/run_fuzz.sh FUZZ_DIR SECONDS HARNESS...
# For each HARNESS: $FUZZ_DIR/bin/fuzz_HARNESS, seeded from the committed
# tests/fuzz/corpus/HARNESS/ (read only) and $FUZZ_DIR/corpus/HARNESS/ (where
# new entries go), with tests/fuzz/HARNESS.dict when there is one. A crash,
# hang (-timeout=2), leak, out-of-memory (-rss_limit_mb=2048) or sanitizer
# report fails the harness; libFuzzer saves the input in
# $FUZZ_DIR/artifacts/HARNESS/ and the log stays in $FUZZ_DIR/logs/HARNESS.log.
# Prints one line per harness and "fuzz: N passed, M failed"; exit status 0
# only when M = 0.
set -uo pipefail
cd "$(dirname "$0")/../.."

if [ $# -lt 3 ]; then
  echo "usage: $0 FUZZ_DIR SECONDS HARNESS..." >&2
  exit 2
fi
dir=$1
seconds=$2
shift 2
case $seconds in
  '' | *[!0-9]* | 0) echo "run_fuzz.sh: FUZZ_SECONDS must be a positive whole number" >&2; exit 2 ;;
esac

# Longest input per harness: a few hundred SRDO operations, one link frame
# and a bit, a cell file a little larger than the shipped one, a few log lines.
declare -A max_len=([srdo]=4096 [link]=80 [config]=8192 [bus_log]=2048)

# UBSan is built not to recover; the stack trace helps reading the report.
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export ASAN_OPTIONS=${ASAN_OPTIONS:-}${ASAN_OPTIONS:+:}abort_on_error=0:detect_leaks=1

passed=0
failed=0
failed_names=()
echo "fuzz: $# harnesses, ${seconds} s each"
for h in "$@"; do
  bin="$dir/bin/fuzz_$h"
  seeds="tests/fuzz/corpus/$h"
  corpus="$dir/corpus/$h"
  artifacts="$dir/artifacts/$h"
  log="$dir/logs/$h.log"
  mkdir -p "$corpus" "$artifacts" "$(dirname "$log")"
  if [ ! -x "$bin" ] || [ ! -d "$seeds" ]; then
    echo "fuzz $h: FAILED ($bin or $seeds missing)"
    failed=$((failed + 1)); failed_names+=("$h"); continue
  fi
  args=(-max_total_time="$seconds" -timeout=2 -rss_limit_mb=2048 -max_len="${max_len[$h]:-4096}"
        -print_final_stats=1 -artifact_prefix="$artifacts/")
  [ -f "tests/fuzz/$h.dict" ] && args+=(-dict="tests/fuzz/$h.dict")
  start=$(date +%s.%N)
  "$bin" "${args[@]}" "$corpus" "$seeds" >"$log" 2>&1
  rc=$?
  end=$(date +%s.%N)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -n 1)
  entries=$(find "$corpus" -type f | wc -l)
  took=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.0f", b - a }')
  # Any sanitizer or libFuzzer error line fails the run, whatever the exit status.
  if [ $rc -eq 0 ] && ! grep -qE '^(==[0-9]+==)?ERROR: |runtime error:|^SUMMARY: ' "$log"; then
    result=ok
    passed=$((passed + 1))
  else
    what=$(grep -m 1 -oE 'ERROR: libFuzzer: [a-z-]+|ERROR: [A-Za-z]+Sanitizer: [a-z-]+|runtime error: .*' "$log")
    artifact=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | head -n 1)
    result="FAILED (exit $rc: ${what:-see $log}${artifact:+; input $artifact})"
    failed=$((failed + 1)); failed_names+=("$h")
  fi
  printf 'fuzz %s: %s executions in %s s (%s/s), corpus %s entries: %s\n' \
    "$h" "${execs:-?}" "$took" "${rate:-?}" "$entries" "$result"
  if [ "$result" != ok ]; then
    grep -E -A 30 '^(==[0-9]+==)?ERROR: |runtime error:|fuzz invariant failed' "$log" | head -n 40 |
      sed 's/^/    | /'
  fi
done
[ $failed -eq 0 ] || echo "failed: ${failed_names[*]} (logs in $dir/logs/)"
echo "fuzz: $passed passed, $failed failed"
[ $failed -eq 0 ]
