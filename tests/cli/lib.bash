# Shared bookkeeping of the command-line checks (sourced, not run):
#   pass                          count a passed check
#   fail DESCRIPTION [DETAIL]     count a failed one, show up to 40 lines of DETAIL
#   summary NAME                  list the failures, print "NAME: N passed, N failed",
#                                 return non-zero when any failed
passed=0
failed=0
failures=()
pass() { passed=$((passed + 1)); }
fail() {
  failed=$((failed + 1)); failures+=("$1")
  echo "  FAIL: $1"
  if [ $# -ge 2 ] && [ -s "$2" ]; then head -n 40 "$2" | sed 's/^/    | /'; fi
}
summary() {
  if [ "$failed" -ne 0 ]; then
    echo "failed:"
    printf '  %s\n' "${failures[@]}"
  fi
  echo "$1: $passed passed, $failed failed"
  [ "$failed" -eq 0 ]
}

# Shared by the checks that boot the flashed images on the host's QEMU:
#   scratch                       $tmp a new directory, $pids the background
#                                 processes; at exit both killed and removed
#   virt_board SERIAL ELF [OPTION...]
#                                 ELF on QEMU's `virt` as the images run
#                                 there (Cortex-A53, 128 MiB, both CTU CAN
#                                 FD cores on buses of their own, $param as
#                                 the parameter block), its UART into the
#                                 file SERIAL, OPTIONs added, in the
#                                 background: its pid in $qemu_pid
scratch() {
  tmp=$(mktemp -d)
  pids=()
  trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; rm -rf "$tmp"' EXIT
}
virt_board() {
  local serial=$1 elf=$2
  shift 2
  qemu-system-aarch64 -M virt,highmem=off -cpu cortex-a53 -m 128M -nodefaults -display none \
    -monitor none -serial file:"$serial" \
    -object can-bus,id=cb0 -object can-bus,id=cb1 -device ctucan_pci,canbus0=cb0,canbus1=cb1 \
    -device loader,file="$param",addr=0x40200000,force-raw=on "$@" -kernel "$elf" &
  qemu_pid=$!
  pids+=("$qemu_pid")
}
