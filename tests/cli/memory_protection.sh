#!/usr/bin/env bash
# The flashed images' memory map (start.S's translation tables), probed on
# QEMU's `virt` board on the host (no vcan, no CAN controller needed). Run
# from the repository root:
#   bash tests/cli/memory_protection.sh [BUILD_DIR]      (default: build)
#
# The board's smoke image does one forbidden access when its parameter
# block starts with "PROB" and a probe's number (QEMU's loader device puts
# them there), and the access must fault with the exception report naming
# its kind (ESR) and its address (FAR):
#   - a write to code, to a constant, to the parameter block: permission
#     fault (ESR 0x9600004f: data abort, write, level 3);
#   - executing a variable or the stack: permission fault (ESR 0x8600000f:
#     instruction abort, level 3);
#   - a read of the page after the loaded image and of the exception
#     stack's guard page: translation fault (ESR 0x96000007);
#   - each probed address lies where the image's symbols say it should
#     (code below __text_end, and so on), so a probe cannot pass by hitting
#     some other unmapped page;
#   - a probe number the image does not know makes no access.
# The main stack's guard page is probed by tests/target/board_smoke.sh,
# after the image has run.
# Ends with "memory_protection.sh: N passed, M failed"; exit 0 only if M = 0.
set -uo pipefail
build=${1:-build}
source tests/cli/lib.bash
elf=$build/target/board-smoke.elf
if [ ! -f "$elf" ]; then
  fail "$elf not built (make target-board)"
  summary memory_protection.sh
  exit
fi
command -v qemu-system-aarch64 >/dev/null || { fail "no qemu-system-aarch64 (scripts/deps)"; summary memory_protection.sh; exit; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
syms=$(llvm-nm "$elf")
sym() { awk -v n="$1" '$3 == n {print $1}' <<<"$syms"; }

# boot N: run the image with probe N until it halts (at most 20 s); the
# UART's text in $tmp/uart-N.txt.
boot() {
  local n=$1 out=$tmp/uart-$1.txt pid waited=0
  qemu-system-aarch64 -M virt,highmem=off -cpu cortex-a53 -m 128M -nodefaults -display none \
    -monitor none -serial file:"$out" \
    -device loader,addr=0x40200000,data="$(printf '0x%08x424f5250' "$n")",data-len=8 \
    -kernel "$elf" 2>"$tmp/qemu-$n.err" &
  pid=$!
  while [ $waited -lt 200 ] && kill -0 "$pid" 2>/dev/null; do
    grep -qa -e 'halted' -e 'probe: no fault' -e 'probe: unknown' "$out" 2>/dev/null && break
    sleep 0.1
    waited=$((waited + 1))
  done
  sleep 0.1
  kill "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  tr -d '\r' <"$out" >"$out.txt"
}

# probe N NAME ESR LOW HIGH [SAME_PC]: probe N announces NAME at an address
# in [LOW, HIGH) (hexadecimal, no 0x) and faults there with ESR; SAME_PC:
# the faulting instruction is that address (an instruction abort).
probe() {
  local n=$1 name=$2 esr=$3 low=$4 high=$5 same_pc=${6:-} out at pattern
  boot "$n"
  out=$tmp/uart-$n.txt.txt
  at=$(sed -n "s/^probe $name at \(0x[0-9a-f]*\)\$/\1/p" "$out")
  if [ -z "$at" ]; then
    fail "probe $n ($name): not announced" "$out"
    return
  fi
  if (( 16#${at#0x} >= 16#$low && 16#${at#0x} < 16#$high )); then
    pass
  else
    fail "probe $n ($name): $at is not in [0x$low, 0x$high)"
  fi
  pattern="^EXCEPTION vector 4 esr $esr elr 0x[0-9a-f]+ far $at\$"
  [ -n "$same_pc" ] && pattern="^EXCEPTION vector 4 esr $esr elr $at far $at\$"
  if grep -qE "$pattern" "$out"; then
    pass
  else
    fail "probe $n ($name) at $at: no fault $esr there" "$out"
  fi
}

text_end=$(sym __text_end)
rodata_start=$(sym __rodata_start)
rodata_end=$(sym __rodata_end)
data_start=$(sym __data_start)
data_end=$(sym __data_end)
loaded_end=$(sym __loaded_end)
param_start=$(sym __param_image_start)
param_end=$(sym __param_image_end)
stack_bottom=$(sym __stack_bottom)
stack_top=$(sym __stack_top)
eguard=$(sym __exception_stack_guard)
eguard_end=$(sym __exception_stack_bottom)
for v in text_end rodata_start rodata_end data_start data_end loaded_end param_start param_end \
  stack_bottom stack_top eguard eguard_end; do
  [ -n "${!v}" ] || fail "no symbol for $v in $elf"
done

probe 1 "write code" 0x9600004f 40000000 "$text_end"
probe 2 "write constant" 0x9600004f "$rodata_start" "$rodata_end"
probe 3 "execute variable" 0x8600000f "$data_start" "$data_end" same_pc
probe 4 "execute stack" 0x8600000f "$stack_bottom" "$stack_top" same_pc
probe 5 "write parameter block" 0x9600004f "$param_start" "$param_end"
probe 6 "read past image" 0x96000007 "$loaded_end" "$param_start"
probe 7 "read exception stack guard" 0x96000007 "$eguard" "$eguard_end"

boot 99
if grep -qx 'probe: unknown number 99' "$tmp/uart-99.txt.txt" &&
  ! grep -q EXCEPTION "$tmp/uart-99.txt.txt"; then
  pass
else
  fail "probe 99 (unknown): not refused without an access" "$tmp/uart-99.txt.txt"
fi
summary memory_protection.sh
