#!/usr/bin/env bash
# The flashed build fuses no multiply and add (scripts/target-fma-check), run
# from the repository root:
#   bash tests/cli/target_fma_check.sh [BUILD_DIR]      (default: build)
#
#  - the target libraries (channel A's, channel B's and libccd's MPR) hold
#    no fused multiply-add: the images round as the host build does;
#  - a function built for AArch64 with contraction allowed is refused (exit
#    1), named with its count; the same built with -ffp-contract=off passes;
#  - no file, an option other than --help, or a file that cannot be read is
#    a usage error (exit 2); --help prints the usage and exits 0.
# Ends with "target_fma_check.sh: N passed, M failed"; exit status 0 only if M = 0.
set -uo pipefail
build=${1:-build}
source tests/cli/lib.bash
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for lib in libplc-a.a libplc-b.a libccd-b.a; do
  if [ ! -f "$build/target/$lib" ]; then
    fail "$build/target/$lib not built (make target)"
    continue
  fi
  if scripts/target-fma-check "$build/target/$lib" >"$tmp/out" 2>&1; then
    pass
  else
    fail "$lib holds fused multiply-add instructions" "$tmp/out"
  fi
done

printf 'double axpy(double a, double x, double y) { return a * x + y; }\n' >"$tmp/axpy.c"
clang --target=aarch64-none-elf -mcpu=cortex-a53 -O2 -ffp-contract=fast -c "$tmp/axpy.c" \
  -o "$tmp/fused.o"
clang --target=aarch64-none-elf -mcpu=cortex-a53 -O2 -ffp-contract=off -c "$tmp/axpy.c" \
  -o "$tmp/plain.o"
scripts/target-fma-check "$tmp/fused.o" >"$tmp/out" 2>&1
rc=$?
if [ "$rc" -eq 1 ] && grep -q 'fused.o: axpy: 1 fused multiply-add' "$tmp/out"; then
  pass
else
  fail "a contracted a * x + y: exit $rc, not 1 naming axpy" "$tmp/out"
fi
if scripts/target-fma-check "$tmp/plain.o" >"$tmp/out" 2>&1; then
  pass
else
  fail "the same built with -ffp-contract=off is refused" "$tmp/out"
fi

for args in "" "-x $tmp/plain.o" "$tmp/missing.o"; do
  # shellcheck disable=SC2086 # the words are the arguments
  scripts/target-fma-check $args >"$tmp/out" 2>&1
  rc=$?
  if [ "$rc" -eq 2 ]; then pass; else fail "target-fma-check '$args' exits $rc, not 2" "$tmp/out"; fi
done
if scripts/target-fma-check --help >"$tmp/out" 2>&1 && grep -q '^Usage: scripts/target-fma-check' "$tmp/out"; then
  pass
else
  fail "--help prints no usage or fails" "$tmp/out"
fi
summary target_fma_check.sh
