#!/usr/bin/env bash
# The flashed images' check of their own code and constants (the CRC-32
# scripts/image-crc records after the link; firmware/flashed/image_check.hpp),
# on QEMU's `virt` board on the host (the CAN controller on buses of its own,
# no vcan). Run from the repository root:
#   bash tests/cli/image_integrity.sh [BUILD_DIR]      (default: build)
#
#  - every built image's recorded CRC-32 matches its bytes (--check);
#  - a copy with one byte of its constants flipped does not (exit 1), nor
#    one with a byte of .data's initial values flipped (their load image
#    lies among the constants; .data runs in RAM); an ELF
#    that is not an AArch64 image, or a truncated one, is refused (exit 2);
#  - constants, or a GOT before .data's load image, that end off the next
#    section's alignment leave no gap in the checked range (linked as the
#    images are: the Makefile's tools and flags), so image-crc records them;
#  - the intact images boot: channel A's and channel B's start events, no
#    image fault, and a health report of the stack's high-water mark, the
#    longest step and the longest background work;
#  - both flipped copies are refused at boot: the "image"/"crc" fault
#    event, named again a second later, no start event and no halt;
#  - a byte of constants flipped in a running image (through QEMU's gdb
#    stub, which writes past the MMU's read-only mapping) halts it with
#    "PANIC: image_crc" within 10 s (two sweeps at the fallback poll: at most
#    4.1 s), and not before the flip.
# Ends with "image_integrity.sh: N passed, M failed"; exit 0 only if M = 0.
set -uo pipefail
build=${1:-build}
source tests/cli/lib.bash
scratch
command -v qemu-system-aarch64 >/dev/null || { fail "no qemu-system-aarch64 (scripts/deps)"; summary image_integrity.sh; exit; }
param=$build/target/param-ga_ol.bin
for f in "$build/target/plc-a.elf" "$build/target/plc-b.elf" "$param"; do
  [ -f "$f" ] || { fail "$f not built (make target)"; summary image_integrity.sh; exit; }
done

# 1. The recorded CRC-32 of every image.
if scripts/image-crc --check "$build"/target/*.elf >"$tmp/check.txt" 2>&1; then
  pass
else
  fail "a built image's recorded CRC-32 does not match" "$tmp/check.txt"
fi

# 2. A flipped byte of constants, and an ELF the script did not link.
sym() { llvm-nm "$1" | awk -v n="$2" '$3 == n {print $1}'; }
# flip_copy ADDRESS OUT: plc-a.elf with bit 2 of the byte the board loads
# at ADDRESS (a load address: .data's load image differs from where it runs)
# flipped, as OUT.
flip_copy() {
  python3 - "$build/target/plc-a.elf" "$2" "$1" <<'PY'
import struct, sys
src, dst, at = sys.argv[1], sys.argv[2], int(sys.argv[3], 16)
d = bytearray(open(src, "rb").read())
phoff, = struct.unpack_from("<Q", d, 0x20)
phentsize, phnum = struct.unpack_from("<HH", d, 0x36)
for i in range(phnum):
    t, _, off, _, paddr, filesz, _, _ = struct.unpack_from("<IIQQQQQQ", d, phoff + i * phentsize)
    if t == 1 and paddr <= at < paddr + filesz:
        d[off + at - paddr] ^= 0x04
        break
else:
    sys.exit("no segment loads 0x%x" % at)
open(dst, "wb").write(d)
PY
}
rodata=$(sym "$build/target/plc-a.elf" __rodata_start)
flip_copy "$(printf '%x' $((16#$rodata + 16)))" "$tmp/flipped.elf"
# A byte of .data's initial values that nothing reads before the check's
# refusal: the RAM test's record, which start.S writes over (a flipped
# pointer among them could crash the image first, which halts it, also
# without torque).
data_start=$(sym "$build/target/plc-a.elf" __data_start)
record=$(sym "$build/target/plc-a.elf" board_ram_fault)
flip_copy "$(printf '%x' $((16#$(sym "$build/target/plc-a.elf" __data_load) + 16#$record - 16#$data_start)))" \
  "$tmp/flipped-data.elf"
# check_exits FILE STATUS PATTERN WHAT: image-crc --check FILE exits STATUS
# with PATTERN in its output.
check_exits() {
  local out=$tmp/$(basename "$1").txt rc
  scripts/image-crc --check "$1" >"$out" 2>&1
  rc=$?
  if [ "$rc" -eq "$2" ] && grep -q "$3" "$out"; then
    pass
  else
    fail "$4: image-crc --check exits $rc" "$out"
  fi
}
check_exits "$tmp/flipped.elf" 1 MISMATCH "a flipped byte of constants"
check_exits "$tmp/flipped-data.elf" 1 MISMATCH "a flipped byte of .data's initial values"
check_exits "$(command -v bash)" 2 "not an AArch64 ELF" "an ELF of another machine"
head -c 4096 "$build/target/plc-a.elf" >"$tmp/truncated.elf"
check_exits "$tmp/truncated.elf" 2 "malformed ELF" "a truncated image"

# Four bytes of constants, then the GOT's 8-aligned word; then twelve bytes
# of constants, the GOT ending 8 bytes off the 16 bytes .data's load image
# is aligned to, and a word of .data.
printf '.section .text.boot,"ax"\n.global _start\n_start: adr x0, c\nadr x1, g\nb _start\n.section .rodata,"a"\nc: .word 1\n.section .got,"aw"\ng: .quad 0\n' \
  >"$tmp/gap.S"
printf '.section .text.boot,"ax"\n.global _start\n_start: adr x0, c\nadr x1, g\nadrp x2, d\nadd x2, x2, :lo12:d\nb _start\n.section .rodata,"a"\nc: .word 1, 2, 3\n.section .got,"aw"\ng: .quad 0\n.section .data,"aw"\nd: .quad 1\n' \
  >"$tmp/gap-data.S"
for gap in gap gap-data; do
  make -s --no-print-directory -f Makefile -f <(printf 'gap-link:\n\t@$(TARGET_GCC) $(TARGET_ARCH) -c %s -o %s && $(TARGET_LD) $(TARGET_LDFLAGS) %s -o %s\n' \
    "$tmp/$gap.S" "$tmp/$gap.o" "$tmp/$gap.o" "$tmp/$gap.elf") gap-link >"$tmp/$gap.txt" 2>&1
  if [ -f "$tmp/$gap.elf" ] && scripts/image-crc "$tmp/$gap.elf" >>"$tmp/$gap.txt" 2>&1; then
    pass
  else
    fail "$gap.S: sections off the next one's alignment leave a gap in the checked range" "$tmp/$gap.txt"
  fi
done

# boot NAME ELF: start ELF with the shipped cell's parameter block, its UART
# in $tmp/NAME.txt and its gdb stub on $tmp/NAME.gdb; QEMU's pid in $qemu_pid.
boot() {
  virt_board "$tmp/$1.txt" "$2" -gdb unix:"$tmp/$1.gdb",server=on,wait=off 2>"$tmp/$1.err"
}
# wait_for NAME TEXT TENTHS: until TEXT is on NAME's UART (bounded).
wait_for() {
  local n=0
  while [ "$n" -lt "$3" ]; do
    grep -q "$2" "$tmp/$1.txt" 2>/dev/null && return 0
    sleep 0.1
    n=$((n + 1))
  done
  return 1
}
# poke NAME ADDRESS: flip bit 2 of the byte at ADDRESS through the gdb stub.
poke() {
  python3 tests/support/gdb_stub.py "$tmp/$1.gdb" flip "$2"
}

for elf in "$build/target/plc-a.elf" "$build/target/plc-b.elf"; do
  ch=$(basename "$elf" .elf)
  ch=${ch#plc-}
  boot "$ch" "$elf"
  if wait_for "$ch" '"event":"start"' 100 && ! grep -q '"check":"image"' "$tmp/$ch.txt"; then
    pass
  else
    fail "plc-$ch.elf: no start event, or an image fault, at boot" "$tmp/$ch.txt"
  fi
  # Two sweeps' time at the fallback poll before the flip: no panic.
  sleep 4
  if grep -q PANIC "$tmp/$ch.txt"; then
    fail "plc-$ch.elf: a panic before anything was flipped" "$tmp/$ch.txt"
  else
    pass
  fi
  # The health report at boot: the stack's high-water mark, the longest
  # step and the longest background work (the CRC slice and the RAM
  # test's step), each a figure.
  missing=""
  for figure in stack_high_water:bytes longest_step:us longest_background:us; do
    grep -q "\"event\":\"health\",\"check\":\"${figure%:*}\",\"value\":null,\"bound\":null,\"detail\":\"${figure#*:}\",\"number\":[1-9]" \
      "$tmp/$ch.txt" || missing+=" ${figure%:*}"
  done
  if [ -z "$missing" ]; then
    pass
  else
    fail "plc-$ch.elf: the health report lacks$missing" "$tmp/$ch.txt"
  fi
  flipped_at=$(date +%s%N)
  if ! poke "$ch" "$(printf '%x' $((16#$(sym "$elf" __rodata_start) + 16)))" 2>"$tmp/poke-$ch.txt"; then
    fail "plc-$ch.elf: the gdb stub did not take the write" "$tmp/poke-$ch.txt"
  elif wait_for "$ch" "PANIC: image_crc" 100; then
    pass
    echo "  plc-$ch.elf: halted $((($(date +%s%N) - flipped_at) / 1000000)) ms after the flip (bounded wait)"
  else
    fail "plc-$ch.elf: no image_crc panic within 10 s of the flip" "$tmp/$ch.txt"
  fi
  kill "$qemu_pid" 2>/dev/null
done

# The two flipped copies at once (each waits the same 3 s for its repeat).
boot flipped "$tmp/flipped.elf"
boot flipped-data "$tmp/flipped-data.elf"
fault='"event":"fault","check":"image","value":null,"bound":null,"detail":"crc"'
for name in flipped flipped-data; do
  if wait_for "$name" "$fault" 100 && ! grep -q '"event":"start"' "$tmp/$name.txt"; then
    pass
  else
    fail "the $name copy: no image fault at boot, or a start event" "$tmp/$name.txt"
  fi
done
# Named again every second, and a refused image is not halted by its sweep.
sleep 3
for name in flipped flipped-data; do
  if [ "$(grep -c "$fault" "$tmp/$name.txt")" -ge 2 ] && ! grep -q -e PANIC -e EXCEPTION "$tmp/$name.txt"; then
    pass
  else
    fail "the $name copy: its fault not named again, or the core halted" "$tmp/$name.txt"
  fi
done
summary image_integrity.sh
