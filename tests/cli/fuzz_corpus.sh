#!/usr/bin/env bash
# The fuzz harnesses' committed corpus as a regression test, run from the
# repository root:   bash tests/cli/fuzz_corpus.sh [BUILD_DIR]   (default: build)
#
#  - each harness of tests/fuzz/ (srdo, link, config, bus_log), built with a
#    plain main() by the normal build ($BUILD/tests/fuzz/replay_<harness>,
#    tests/fuzz/fuzz.mk), runs every input of tests/fuzz/corpus/<harness>/
#    (seeds and the reproducers of faults found and fixed) without a failed
#    invariant, crash or sanitizer report (under make sanitize).
# Ends with "fuzz_corpus.sh: N passed, M failed"; exit status 0 only if M = 0.
set -uo pipefail

build=${1:-build}
corpus=tests/fuzz/corpus
harnesses=(srdo link config bus_log)

if [ ! -d "$corpus" ]; then
  echo "fuzz_corpus.sh: run from the repository root" >&2
  exit 2
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# shellcheck source=tests/cli/lib.bash
source "$(dirname "$0")/lib.bash"

for h in "${harnesses[@]}"; do
  bin="$build/tests/fuzz/replay_$h"
  if [ ! -x "$bin" ]; then
    fail "$h: $bin not built (make all)"
    continue
  fi
  rc=0
  "$bin" "$corpus/$h" >"$tmp/out" 2>&1 || rc=$?
  if [ "$rc" -eq 0 ]; then
    pass
    echo "  $(tail -n 1 "$tmp/out")"
  else
    fail "$h: replay of $corpus/$h exited $rc" "$tmp/out"
  fi
done

summary "fuzz_corpus.sh"
