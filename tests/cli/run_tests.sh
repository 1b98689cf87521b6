#!/usr/bin/env bash
# Self-check of scripts/run-tests, run from the repository root:
#   bash tests/cli/run_tests.sh [BUILD_DIR]      (BUILD_DIR is ignored)
# On a build of its own making (two CMocka-like suites, one passing and one
# failing; two command-line checks, one passing and one failing):
#  - a failing suite and a failing check each count as failed, and are named;
#  - the passing ones count as passed;
#  - run-tests exits non-zero;
#  - with only passing ones it exits 0 and says "suites: 2 passed, 0 failed";
#  - in its inner mode (--vcan-suites, inside with-vcan) a failing vcan suite
#    reports its own status, a passing one 0.
# Ends with "run_tests.sh: N passed, M failed"; exit status 0 only if M = 0.
set -uo pipefail
root=$PWD
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
passed=0
failed=0
check() {  # check DESCRIPTION CONDITION...
  local what=$1; shift
  if "$@"; then passed=$((passed + 1)); else failed=$((failed + 1)); echo "  FAIL: $what"; fi
}
suite() {  # suite PATH STATUS: a stand-in CMocka binary
  mkdir -p "$(dirname "$1")"
  if [ "$2" -eq 0 ]; then
    printf '#!/bin/sh\necho "[==========] 1 test(s) run."\necho "[  PASSED  ] 1 test(s)."\n' >"$1"
  else
    printf '#!/bin/sh\necho "[  FAILED  ] 1 test(s), listed below:"\nexit 1\n' >"$1"
  fi
  chmod +x "$1"
}
cli() {  # cli PATH STATUS: a stand-in command-line check
  mkdir -p "$(dirname "$1")"
  printf '#!/bin/bash\nexit %d\n' "$2" >"$1"
}

suite "$tmp/mixed/tests/test_good" 0
suite "$tmp/mixed/tests/test_bad" 1
cli "$tmp/mixed-cli/good.sh" 0
cli "$tmp/mixed-cli/bad.sh" 3
# Not the caller's vcan build (make sanitize sets these): no guest here.
export -n VCAN_BUILD VCAN_WRAP
RUN_TESTS_CLI_DIR=$tmp/mixed-cli "$root/scripts/run-tests" "$tmp/mixed" >"$tmp/mixed.out" 2>&1
rc=$?
check "run-tests exits non-zero when a suite and a check fail (exit $rc)" [ "$rc" -ne 0 ]
check "the failing suite and check are named" grep -q '^failed: test_bad bad.sh$' "$tmp/mixed.out"
check "the closing line counts two passed and two failed" grep -q '^suites: 2 passed, 2 failed$' "$tmp/mixed.out"

# The inner mode that runs inside with-vcan: one status line per vcan suite.
suite "$tmp/mixed/tests/vcan/test_vgood" 0
suite "$tmp/mixed/tests/vcan/test_vbad" 1
mkdir -p "$tmp/no-scenarios"
RUN_TESTS_VCAN_DIR=$tmp/no-scenarios "$root/scripts/run-tests" --vcan-suites "$tmp/mixed" >"$tmp/vcan.out" 2>&1
check "inside the guest a failing vcan suite reports its status" grep -q '^vcan-suite test_vbad 1$' "$tmp/vcan.out"
check "inside the guest a passing vcan suite reports 0" grep -q '^vcan-suite test_vgood 0$' "$tmp/vcan.out"

suite "$tmp/good/tests/test_good" 0
cli "$tmp/good-cli/good.sh" 0
RUN_TESTS_CLI_DIR=$tmp/good-cli "$root/scripts/run-tests" "$tmp/good" >"$tmp/good.out" 2>&1
rc=$?
check "run-tests exits 0 when every suite and check passes (exit $rc)" [ "$rc" -eq 0 ]
check "the closing line counts two passed and none failed" grep -q '^suites: 2 passed, 0 failed$' "$tmp/good.out"

[ "$failed" -eq 0 ] || sed 's/^/    | /' "$tmp/mixed.out" "$tmp/vcan.out" "$tmp/good.out"
echo "run_tests.sh: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
