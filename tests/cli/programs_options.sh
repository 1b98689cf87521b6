#!/usr/bin/env bash
# The command-line conventions of every program of the project (those of
# can-utils' tools; firmware/app/cli.hpp), run from the repository root:
#   bash tests/cli/programs_options.sh [BUILD_DIR]      (default: build)
#
# For each program:
#  - --help exits 0, with the usage (a "Usage:" line and the exit statuses) on
#    stdout and nothing on stderr; -h prints the same;
#  - an unknown option exits 2, names the option on the first line of stderr,
#    then the usage follows there, and nothing goes to stdout;
#  - an option without its argument exits 2 and names the option;
#  - a missing FILE (where the program reads one) exits 2 with the errno text
#    "No such file or directory".
# Nothing here needs a CAN interface: the checks end before any is opened.
# The benchmarks of build/bench are checked when built (make bench-build),
# else said to be skipped.
# Ends with "programs_options.sh: N passed, M failed"; exit status 0 only if M = 0.
set -uo pipefail

build=${1:-build}
if [ ! -f config/ga_ol.toml ]; then
  echo "programs_options.sh: run from the repository root" >&2
  exit 2
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
missing=$tmp/no_such_file

# shellcheck source=tests/cli/lib.bash
source "$(dirname "$0")/lib.bash"

ok() { pass; echo "  ok: $1"; }
check() {  # check NAME DETAIL_FILE COMMAND...: one named line
  local name=$1 detail=$2; shift 2
  if "$@"; then ok "$name"; else fail "$name" "$detail"; fi
}

run() {  # run ARGS...: $prog with ARGS; rc, $tmp/out and $tmp/err
  rc=0
  "${prog[@]}" "$@" >"$tmp/out" 2>"$tmp/err" </dev/null || rc=$?
}

# check_help NAME
check_help() {
  run --help
  check "$1: --help exits 0" "$tmp/err" test "$rc" -eq 0
  check "$1: --help prints the usage on stdout" "$tmp/out" \
    bash -c "grep -q '^Usage: ' '$tmp/out' && grep -q 'Exit status' '$tmp/out'"
  check "$1: --help prints nothing on stderr" "$tmp/err" test ! -s "$tmp/err"
  cp "$tmp/out" "$tmp/help"
  run -h
  check "$1: -h prints what --help prints" "$tmp/out" \
    bash -c "[ $rc -eq 0 ] && cmp -s '$tmp/help' '$tmp/out'"
}

# check_unknown NAME: an unknown option before otherwise good arguments
check_unknown() {
  local name=$1; shift
  run --no-such-option "$@"
  check "$name: an unknown option exits 2" "$tmp/err" test "$rc" -eq 2
  check "$name: an unknown option is named on stderr's first line" "$tmp/err" \
    bash -c "head -n 1 '$tmp/err' | grep -q -- '--no-such-option'"
  check "$name: an unknown option is followed by the usage on stderr" "$tmp/err" \
    bash -c "sed 1d '$tmp/err' | grep -q '^Usage: '"
  check "$name: an unknown option prints nothing on stdout" "$tmp/out" test ! -s "$tmp/out"
}

# check_no_argument NAME OPTION [ARGS BEFORE IT...]: OPTION last, without its argument
check_no_argument() {
  local name=$1 option=$2; shift 2
  run "$@" "$option"
  check "$name: $option without its argument exits 2 naming it" "$tmp/err" \
    bash -c "[ $rc -eq 2 ] && head -n 1 '$tmp/err' | grep -q -- '$option'"
}

# check_missing NAME WHAT ARGS...: ARGS name a file that does not exist
check_missing() {
  local name=$1 what=$2; shift 2
  run "$@"
  check "$name: a missing $what exits 2 with the errno text" "$tmp/err" \
    bash -c "[ $rc -eq 2 ] && grep -q 'No such file or directory' '$tmp/err'"
}

cell=config/ga_ol.toml
scenario=sim/scenarios/nominal_strokes.toml

program() {  # program NAME PATH: sets prog; false (and says so) when PATH is not built
  prog=("$2")
  echo "$1 ($2)"
  [ -x "$2" ]
}

if program plc "$build/bin/plc"; then
  check_help plc
  check_unknown plc --channel a --config "$cell"
  check_no_argument plc --config --channel a
  check_missing plc "cell file" --channel a --config "$missing"
  run --channel c --config "$cell"
  check "plc: a bad --channel value exits 2 naming it" "$tmp/err" \
    bash -c "[ $rc -eq 2 ] && head -n 1 '$tmp/err' | grep -q -- \"--channel 'c'\""
else
  fail "plc: $build/bin/plc not built (make all)"
fi

if program plc-fi "$build/bin/plc-fi"; then
  check_help plc-fi
  check_unknown plc-fi --channel a --config "$cell"
  check_no_argument plc-fi --fi --channel a --config "$cell"
  check_missing plc-fi "cell file" --channel a --config "$missing"
  run --channel a --config "$cell" --fi explode:3
  check "plc-fi: a bad --fi value exits 2 before any interface is opened" "$tmp/err" \
    bash -c "[ $rc -eq 2 ] && head -n 1 '$tmp/err' | grep -q -- \"--fi 'explode:3'\""
else
  fail "plc-fi: $build/bin/plc-fi not built (make all)"
fi

if program plc-replay "$build/bin/plc-replay"; then
  check_help plc-replay
  check_unknown plc-replay --config "$cell" "$missing.log"
  check_no_argument plc-replay --config
  check_missing plc-replay "cell file" --config "$missing" "$missing.log"
  check_missing plc-replay log --config "$cell" "$missing.log"
else
  fail "plc-replay: $build/bin/plc-replay not built (make all)"
fi

if program plc-check "$build/bin/plc-check"; then
  check_help plc-check
  check_unknown plc-check --config "$cell" --states "$missing.csv"
  check_no_argument plc-check --states --config "$cell"
  check_missing plc-check "cell file" --config "$missing" --states "$missing.csv"
  check_missing plc-check "states CSV" --config "$cell" --states "$missing.csv"
else
  fail "plc-check: $build/bin/plc-check not built (make all)"
fi

if program plc-limits "$build/bin/plc-limits"; then
  check_help plc-limits
  check_unknown plc-limits --config "$cell"
  check_no_argument plc-limits --config
  check_missing plc-limits "cell file" --config "$missing"
else
  fail "plc-limits: $build/bin/plc-limits not built (make all)"
fi

if program plc-param "$build/bin/plc-param"; then
  check_help plc-param
  check_unknown plc-param --config "$cell" --output "$tmp/image.bin"
  check_no_argument plc-param --output --config "$cell"
  check_no_argument plc-param --show
  check_missing plc-param "cell file" --config "$missing" --output "$tmp/image.bin"
  check_missing plc-param image --show "$missing.bin"
  run --show "$missing.bin" --config "$cell"
  check "plc-param: --show with --config exits 2 naming --show" "$tmp/err" \
    bash -c "[ $rc -eq 2 ] && head -n 1 '$tmp/err' | grep -q -- '--show'"
else
  fail "plc-param: $build/bin/plc-param not built (make all)"
fi

if program can-budget "$build/bin/can-budget"; then
  check_help can-budget
  check_unknown can-budget --config "$cell"
  check_no_argument can-budget --bitrate --config "$cell"
  check_missing can-budget "cell file" --config "$missing"
  run --config "$cell" --bitrate 3
  check "can-budget: a bad --bitrate value exits 2 naming it" "$tmp/err" \
    bash -c "[ $rc -eq 2 ] && head -n 1 '$tmp/err' | grep -q -- \"--bitrate '3'\""
else
  fail "can-budget: $build/bin/can-budget not built (make all)"
fi

if program sim "$build/bin/sim"; then
  check_help sim
  check_unknown sim --fast --scenario "$scenario"
  check_no_argument sim --scenario --fast
  check_missing sim scenario --fast --scenario "$missing.toml"
  check_missing sim "cell file" --fast --scenario "$scenario" --config "$missing"
  run --fast --scenario "$scenario" --latency-us x
  check "sim: a bad --latency-us value exits 2 naming it" "$tmp/err" \
    bash -c "[ $rc -eq 2 ] && head -n 1 '$tmp/err' | grep -q -- \"--latency-us 'x'\""
  run --scenario "$scenario" --record-link "$tmp/link.log"
  check "sim: --record-link without --fast exits 2 naming it" "$tmp/err" \
    bash -c "[ $rc -eq 2 ] && head -n 1 '$tmp/err' | grep -q -- '--record-link needs --fast'"
else
  fail "sim: $build/bin/sim not built (make all)"
fi

if program plc-view "$build/bin/plc-view"; then
  check_help plc-view
  check_unknown plc-view --config "$cell" --log "$missing.log"
  check_no_argument plc-view --log --config "$cell"
  check_missing plc-view "cell file" --config "$missing" --log "$missing.log"
  check_missing plc-view log --config "$cell" --log "$missing.log"
  run --config "$cell" --log "$missing.log" --port 0
  check "plc-view: a bad --port value exits 2 naming it" "$tmp/err" \
    bash -c "[ $rc -eq 2 ] && head -n 1 '$tmp/err' | grep -q -- \"--port '0'\""
  run --config "$cell" --export "$tmp/page.html"
  check "plc-view: --export without --log exits 2 naming both" "$tmp/err" \
    bash -c "[ $rc -eq 2 ] && head -n 1 '$tmp/err' | grep -q -- '--export needs --log'"
else
  fail "plc-view: $build/bin/plc-view not built (make all)"
fi

# can-inject reads no file, and opens its log only after both interfaces,
# which need CAN (tests/inject/smoke_vcan.sh checks those on vcan).
if program can-inject "$build/bin/can-inject"; then
  check_help can-inject
  check_unknown can-inject --robot vcan2 --plc vcan0
  check_no_argument can-inject --plc --robot vcan2
else
  fail "can-inject: $build/bin/can-inject not built (make all)"
fi

for h in srdo link config bus_log; do
  if program "replay_$h" "$build/tests/fuzz/replay_$h"; then
    check_help "replay_$h"
    check_unknown "replay_$h" "tests/fuzz/corpus/$h"
    check_missing "replay_$h" input "$missing"
  else
    fail "replay_$h: $build/tests/fuzz/replay_$h not built (make all)"
  fi
done

# Built by make vcan-guest (part of make all), always under build/vcan-guest.
if program fp-stress build/vcan-guest/fp-stress; then
  check_help fp-stress
  check_unknown fp-stress --self-test
  check_no_argument fp-stress --seed
else
  fail "fp-stress: build/vcan-guest/fp-stress not built (make all)"
fi

if program e2e_reaction "$build/bench/e2e_reaction"; then
  check_help e2e_reaction
  check_unknown e2e_reaction --config "$cell"
  check_no_argument e2e_reaction --trips --config "$cell"
  check_missing e2e_reaction "cell file" --config "$missing"
else
  echo "  skipped: not built (make bench-build)"
fi

if program e2e_echo "$build/bench/e2e_echo"; then
  check_help e2e_echo
  check_unknown e2e_echo
  check_no_argument e2e_echo --iface
  check_no_argument e2e_echo --rt-priority
else
  echo "  skipped: not built (make bench-build)"
fi

if program worst_case "$build/bench/worst_case"; then
  check_help worst_case
  check_unknown worst_case
else
  echo "  skipped: not built (make bench-build)"
fi

summary programs_options.sh
