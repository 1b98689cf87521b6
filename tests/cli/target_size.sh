#!/usr/bin/env bash
# The flashed images' static worst stack (scripts/target-size), run from the
# repository root:
#   bash tests/cli/target_size.sh [BUILD_DIR]      (default: build)
#
#  - target-size reports both images and exits 0: every call from
#    target_main reaches code in the image (or one of the two it names);
#  - each image's worst stack, with the stack's last reserve
#    (kStackReserveBytes), fits the stack the linker script gives it, and
#    its exception stack's figure (the larger of the exception entry's
#    chain and the runtime RAM test's march, which also runs there) fits
#    the exception stack;
#  - the analysis is given the objects the image was linked from and no
#    other (not the smoke image's, whose target_main is another; libccd's
#    for channel B, built apart), the same however the image is named;
#  - no chain from the exception entry, or none from the march, makes
#    target-size exit 1, naming the root;
#  - the exception stack's figure is the larger of the two chains;
#  - the figure is the root's own chain, not its frame inside another's;
#  - a call into code not in the image makes target-size exit 1, naming it
#    (a stack-usage that reports one).
# Ends with "target_size.sh: N passed, M failed"; exit status 0 only if M = 0.
set -uo pipefail
build=${1:-build}
source tests/cli/lib.bash
reserve_bytes=$(sed -n 's/.*kStackReserveBytes = \([0-9]*\)U;.*/\1/p' firmware/target/runtime.hpp)
[ -n "$reserve_bytes" ] || { echo "target_size.sh: no kStackReserveBytes in firmware/target/runtime.hpp" >&2; exit 2; }
for elf in "$build/target/plc-a.elf" "$build/target/plc-b.elf"; do
  if [ ! -f "$elf" ]; then
    fail "$elf not built (make target)"
    continue
  fi
  out=$(scripts/target-size "$elf" 2>&1)
  rc=$?
  if [ "$rc" -eq 0 ]; then pass; else fail "target-size $(basename "$elf") exits $rc" <(echo "$out"); fi
  worst=$(awk -v e="$(basename "$elf")" '$1 == e {print $5}' <<<"$out")
  syms=$(llvm-nm "$elf")
  bottom=$(awk '$3 == "__stack_bottom" {print $1}' <<<"$syms")
  top=$(awk '$3 == "__stack_top" {print $1}' <<<"$syms")
  if ! [[ $worst =~ ^[0-9]+$ ]] || [ -z "$bottom" ] || [ -z "$top" ]; then
    fail "$(basename "$elf"): no worst stack or no stack symbols" <(echo "$out")
    continue
  fi
  size=$((16#$top - 16#$bottom))
  if [ "$((worst + reserve_bytes))" -le "$size" ]; then
    pass
  else
    fail "$(basename "$elf"): worst stack $worst + reserve $reserve_bytes exceeds the stack's $size bytes"
  fi
  echo "  $(basename "$elf"): worst stack $worst of $size bytes"
  exception=$(awk -v e="$(basename "$elf")" '$1 == e {print $6}' <<<"$out")
  ebottom=$(awk '$3 == "__exception_stack_bottom" {print $1}' <<<"$syms")
  etop=$(awk '$3 == "__exception_stack_top" {print $1}' <<<"$syms")
  if [[ $exception =~ ^[0-9]+$ ]] && [ -n "$ebottom" ] && [ -n "$etop" ] &&
    [ "$exception" -le "$((16#$etop - 16#$ebottom))" ]; then
    pass
  else
    fail "$(basename "$elf"): exception stack ${exception:-?} does not fit [0x$ebottom, 0x$etop)" <(echo "$out")
  fi
done

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# A stack-usage that records what it was given.
cat >"$tmp/record-args" <<'SU'
#!/usr/bin/env bash
printf '%s\n' "$@" >"$RECORD"
printf '   4096  target_main\n    160  exception_common\n\nReached from the roots but not in the given code: none\n'
SU
chmod +x "$tmp/record-args"
if [ -f "$build/target/plc-a.elf" ] && [ -f "$build/target/plc-b.elf" ]; then
  RECORD=$tmp/args-a STACK_USAGE="$tmp/record-args" scripts/target-size "$build/target/plc-a.elf" >/dev/null 2>&1
  if grep -q '/firmware/target/main\.o$' "$tmp/args-a" && grep -q '/channel_a/checks\.o$' "$tmp/args-a" &&
    ! grep -q 'board_smoke\.o$' "$tmp/args-a"; then
    pass
  else
    fail "target-size gives stack-usage other objects than plc-a's" "$tmp/args-a"
  fi
  # Channel B's image links libccd, whose objects are built elsewhere.
  RECORD=$tmp/args-b STACK_USAGE="$tmp/record-args" scripts/target-size "$build/target/plc-b.elf" >/dev/null 2>&1
  if grep -q '/obj-ccd/ccd-mpr\.o$' "$tmp/args-b" && grep -q '/channel_b/' "$tmp/args-b" &&
    ! grep -q '/channel_a/' "$tmp/args-b"; then
    pass
  else
    fail "target-size gives stack-usage other objects than plc-b's" "$tmp/args-b"
  fi
  # The same objects whichever way the image is spelt and wherever it runs.
  abs=$(realpath "$build/target/plc-a.elf")
  (cd "$tmp" && RECORD=$tmp/args-abs STACK_USAGE="$tmp/record-args" "$OLDPWD/scripts/target-size" "$abs" >/dev/null 2>&1)
  RECORD=$tmp/args-dot STACK_USAGE="$tmp/record-args" scripts/target-size "./$build/target/plc-a.elf" >/dev/null 2>&1
  if [ -s "$tmp/args-abs" ] && cmp -s "$tmp/args-a" "$tmp/args-abs" && cmp -s "$tmp/args-a" "$tmp/args-dot"; then
    pass
  else
    fail "target-size's objects depend on how the image is named" <(diff "$tmp/args-a" "$tmp/args-abs"; diff "$tmp/args-a" "$tmp/args-dot")
  fi
fi

# figures_with NAME REPORT FIGURES WHAT: a stack-usage printing REPORT makes
# target-size give plc-a the worst and exception-stack FIGURES.
figures_with() {
  printf '#!/usr/bin/env bash\nprintf %%s %q\n' "$2" >"$tmp/$1"
  chmod +x "$tmp/$1"
  [ -f "$build/target/plc-a.elf" ] || return
  out=$(STACK_USAGE="$tmp/$1" scripts/target-size "$build/target/plc-a.elf" 2>&1)
  if [ "$(awk '$1 == "plc-a.elf" {print $5, $6}' <<<"$out")" = "$3" ]; then
    pass
  else
    fail "$4" <(echo "$out")
  fi
}
# A report whose deepest chain passes through target_main: the figure is
# target_main's own chain, not the frame in the other one.
figures_with nested $'   5392  other_root\n      128     other_root\n      288     target_main\n\n   5264  target_main\n      288     target_main\n\n    160  exception_common\n\n     96  board_ram_block\n\nReached from the roots but not in the given code: none\n' \
  "5264 160" "target-size takes a frame inside another root's chain for target_main's figure"
# The exception stack's figure is the larger of its two users': the
# exception report and the runtime RAM test's march of a main-stack block.
figures_with march $'   5264  target_main\n\n    160  exception_common\n\n    400  board_ram_block\n\nReached from the roots but not in the given code: none\n' \
  "5264 400" "target-size's exception stack is not the larger of the report's and the march's chains"

# refused_with NAME REPORT PATTERN WHAT: a stack-usage printing REPORT makes
# target-size exit 1 with PATTERN in its message.
refused_with() {
  printf '#!/usr/bin/env bash\nprintf %%s %q\n' "$2" >"$tmp/$1"
  chmod +x "$tmp/$1"
  [ -f "$build/target/plc-a.elf" ] || return
  out=$(STACK_USAGE="$tmp/$1" scripts/target-size "$build/target/plc-a.elf" 2>&1)
  rc=$?
  if [ "$rc" -eq 1 ] && grep -q "$3" <<<"$out"; then
    pass
  else
    fail "$4: target-size exits $rc" <(echo "$out")
  fi
}
refused_with no-exception $'   4096  target_main\n     96  board_ram_block\n\nReached from the roots but not in the given code: none\n' \
  exception_common "no chain from the exception entry"
refused_with no-march $'   4096  target_main\n    160  exception_common\n\nReached from the roots but not in the given code: none\n' \
  board_ram_block "no chain from the runtime RAM test's march"
refused_with not-given $'   4096  target_main\n    160  exception_common\n     96  board_ram_block\n\nReached from the roots but not in the given code: .text (from exception_vectors); virtual send() (from plc::X::y(int, int))\n' \
  "virtual send()" "a call into code not in the image"
summary target_size.sh
