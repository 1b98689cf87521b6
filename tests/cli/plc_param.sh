#!/usr/bin/env bash
# Command-line tests of plc-param (docs/PARAM_IMAGE.md), run from the
# repository root:
#   bash tests/cli/plc_param.sh [BUILD_DIR]      (default: build)
#
#  - the image of every good cell is written (exit 0), is 634 bytes long and
#    shows as valid (exit 0) with both channels' signatures equal to the one
#    plc-limits reports for the cell;
#  - the same cell gives the same bytes twice;
#  - a flipped byte shows as param_crc, an erased block as param_missing, a
#    truncated image as param_length (exit 1, the name on stderr);
#  - a bad cell is refused with exit 2 and no image is written.
# Ends with "plc_param.sh: N passed, M failed"; exit status 0 only if M = 0.
set -uo pipefail

build=${1:-build}
bin="$build/bin/plc-param"
limits="$build/bin/plc-limits"
if [ ! -f config/ga_ol.toml ]; then
  echo "plc_param.sh: run from the repository root" >&2
  exit 2
fi
if [ ! -x "$bin" ] || [ ! -x "$limits" ]; then
  echo "plc_param.sh: $bin or $limits not found (make all)" >&2
  exit 2
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# shellcheck source=tests/cli/lib.bash
source "$(dirname "$0")/lib.bash"

check() {  # check NAME COMMAND...
  local name=$1; shift
  if "$@"; then pass; echo "  ok: $name"; else fail "$name" "$tmp/err"; fi
}

good=(config/ga_ol.toml tests/configs/good/*.toml)
echo "good cells: ${#good[@]}"
for f in "${good[@]}"; do
  name=$(basename "$f" .toml)
  img="$tmp/$name.bin"
  rc=0
  "$bin" --config "$f" --output "$img" 2>"$tmp/err" || rc=$?
  check "$name: written" test "$rc" -eq 0
  check "$name: 634 bytes" test "$(stat -c %s "$img" 2>/dev/null)" = 634
  rc=0
  "$bin" --show "$img" >"$tmp/show" 2>"$tmp/err" || rc=$?
  check "$name: shows as valid" bash -c "[ $rc -eq 0 ] && grep -q '^verifies = true' '$tmp/show'"
  sig=$("$limits" --config "$f" 2>/dev/null | sed -n 's/^signature = "0x\(.*\)"$/\1/p' | head -n 1)
  check "$name: both signatures are plc-limits' ($sig)" \
    bash -c "grep -q '^signature_a = 0x$sig\$' '$tmp/show' && grep -q '^signature_b = 0x$sig\$' '$tmp/show'"
done

img="$tmp/ga_ol.bin"
"$bin" --config config/ga_ol.toml --output "$tmp/again.bin" 2>"$tmp/err"
check "the same cell gives the same bytes" cmp -s "$img" "$tmp/again.bin"

refused() {  # refused NAME FILE ERROR: --show FILE exits 1 naming ERROR on stderr
  local rc=0
  "$bin" --show "$2" >"$tmp/show" 2>"$tmp/err" || rc=$?
  check "$1 is refused as $3" \
    bash -c "[ $rc -eq 1 ] && grep -q '$3' '$tmp/err' && grep -q '^verifies = false' '$tmp/show'"
}

cp "$img" "$tmp/flipped.bin"
printf '\x5a' | dd of="$tmp/flipped.bin" bs=1 seek=300 conv=notrunc 2>/dev/null
refused "a flipped byte" "$tmp/flipped.bin" param_crc
head -c 4096 /dev/zero | tr '\0' '\377' >"$tmp/erased.bin"
refused "an erased block" "$tmp/erased.bin" param_missing
head -c 600 "$img" >"$tmp/short.bin"
refused "a truncated image" "$tmp/short.bin" param_length

bad_cells=(tests/configs/bad/*.toml)
bad=${bad_cells[0]}
rc=0
"$bin" --config "$bad" --output "$tmp/bad.bin" >"$tmp/out" 2>"$tmp/err" || rc=$?
check "a bad cell is refused with exit 2" test "$rc" -eq 2
check "a bad cell writes no image" test ! -e "$tmp/bad.bin"

summary plc_param.sh
