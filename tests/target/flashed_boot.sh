#!/usr/bin/env bash
# The flashed images boot, and a bad parameter image keeps torque off with
# the fault named. Inside scripts/with-vcan, from the repository root:
#   scripts/with-vcan bash tests/target/flashed_boot.sh BUILD_DIR
# Each case flashes build/target/plc-a.elf and/or plc-b.elf with a parameter
# image (scripts/target-run), records the field bus (candump) and the UARTs
# for a few seconds after the boot, then powers the boards off (SIGKILL):
#   boot:            both images on the cell's image: each logs its start
#                    event with the cell's signature and sends its STO half
#                    as safe torque off in start-up (0x00, state 3), every
#                    cycle, the two halves a valid pair;
#   flipped_byte:    channel A on the image with one payload byte flipped;
#   wrong_version:   channel A on an image of format version 2 (CRC right);
#   absent:          channel A with no image flashed (the block erased);
#   other_cell:      channel A on the cell, channel B on a cell with another
#                    TCP speed limit (each image valid on its own), the
#                    drives and the handle sending (icd_producer.py) so that
#                    both decide on the same cycles and see each other's.
# The first three: the fault named on channel A's UART (param_crc,
# param_version, param_missing) and no STO half of A on the bus (the drive
# holds no pair: torque off). other_cell: both channels in fault (state 2)
# with "signature" named, torque off.
# Ends with "flashed_boot.sh: N passed, M failed"; exit 0 only if M = 0.
set -uo pipefail
build=${1:-build}
cell=${FLASHED_CELL:-tests/configs/good/ga_ol_20ms.toml}
observe_s=${FLASHED_OBSERVE_S:-2}
passed=0
failed=0
pass() { passed=$((passed + 1)); echo "  ok: $1"; }
fail() { failed=$((failed + 1)); echo "  FAIL: $1"; }
finish() {
  echo "flashed_boot.sh: $passed passed, $failed failed"
  [ "$failed" -eq 0 ]
  exit
}
for f in "$build/target/plc-a.elf" "$build/target/plc-b.elf" "$build/bin/plc-param"; do
  [ -f "$f" ] || { fail "$f not built (make target)"; finish; }
done
tmp=$(mktemp -d)
pids=()
cleanup() {
  local p
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  if [ "${FLASHED_KEEP:-}" = 1 ]; then echo "flashed_boot.sh: logs kept in $tmp" >&2; else rm -rf "$tmp"; fi
}
trap cleanup EXIT

# The images: the cell's, and the bad ones made from it.
"$build/bin/plc-param" --config "$cell" --output "$tmp/good.bin" >/dev/null || { fail "plc-param"; finish; }
sed 's/^tcp_speed_max_m_s *=.*/tcp_speed_max_m_s = 1.25/' "$cell" >"$tmp/other_cell.toml"
"$build/bin/plc-param" --config "$tmp/other_cell.toml" --output "$tmp/other.bin" >/dev/null ||
  { fail "plc-param on the other cell"; finish; }
python3 - "$tmp" <<'PY'
import struct, sys, zlib
tmp = sys.argv[1]
good = bytearray(open(f"{tmp}/good.bin", "rb").read())
flipped = bytearray(good)
flipped[12 + 100] ^= 0x01            # a payload byte (PARAM_IMAGE.md: payload from offset 12)
open(f"{tmp}/flipped.bin", "wb").write(flipped)
version = bytearray(good)
struct.pack_into("<H", version, 4, 2)  # format version 2, CRC made right again
struct.pack_into("<I", version, len(version) - 4, zlib.crc32(bytes(version[:-4])))
open(f"{tmp}/version.bin", "wb").write(version)
PY
signature=$("$build/bin/plc-param" --show "$tmp/good.bin" | sed -n 's/^signature_a *[=:] *\(0x[0-9A-Fa-f]*\).*/\1/p')

period_ms=$(sed -n '/^\[cycle\]/,/^\[/{s/^period_ms *= *\([0-9]*\).*/\1/p}' "$cell" | head -n 1)

# run_case NAME A_ARGS B_ARGS [producer]: the boards powered, observed (with
# the drives and the handle sending when "producer": the two channels then
# decide on the same cycles, as on a machine), powered off.
run_case() {
  local name=$1 a_args=$2 b_args=$3 with=${4:-} pa='' pb='' dump
  candump -L vcan0 >"$tmp/$name.bus" 2>/dev/null &
  dump=$!
  pids+=("$dump")
  if [ -n "$a_args" ]; then
    # shellcheck disable=SC2086
    scripts/target-run --channel a $a_args --build "$build" --events "$tmp/$name.a.jsonl" \
      2>"$tmp/$name.a.err" &
    pa=$!
    pids+=("$pa")
  fi
  if [ -n "$b_args" ]; then
    # shellcheck disable=SC2086
    scripts/target-run --channel b $b_args --build "$build" --events "$tmp/$name.b.jsonl" \
      2>"$tmp/$name.b.err" &
    pb=$!
    pids+=("$pb")
  fi
  # Booted when the UART has its first line (a start event or a fault).
  local logs=()
  [ -n "$pa" ] && logs+=("$tmp/$name.a.jsonl")
  [ -n "$pb" ] && logs+=("$tmp/$name.b.jsonl")
  for _ in $(seq 200); do
    local all=1 l
    for l in "${logs[@]}"; do [ -s "$l" ] || all=0; done
    [ "$all" -eq 1 ] && break
    sleep 0.1
  done
  if [ "$with" = producer ]; then
    python3 tests/thirdparty/icd_producer.py --iface vcan0 --period-ms "$period_ms" \
      --scenario "hold:${observe_s}s" >"$tmp/$name.producer" 2>&1
  else
    sleep "$observe_s"
  fi
  exec 3>&2 2>/dev/null  # no "Killed" notice from bash for the boards powered off
  [ -n "$pa" ] && kill -9 "$pa"
  [ -n "$pb" ] && kill -9 "$pb"
  sleep 0.2
  kill "$dump"
  wait
  exec 2>&3 3>&-
}

echo "cell $cell; each case observed ${observe_s} s after the boot"
run_case boot "--param $tmp/good.bin" "--param $tmp/good.bin"
run_case flipped_byte "--param $tmp/flipped.bin" ""
run_case wrong_version "--param $tmp/version.bin" ""
run_case absent "--no-param" ""
run_case other_cell "--param $tmp/good.bin" "--param $tmp/other.bin" producer

python3 - "$tmp" "$signature" <<'PY' >"$tmp/checks.out"
import json, sys
tmp, signature = sys.argv[1], sys.argv[2]
sys.path.insert(0, "tests/thirdparty")
from icd_producer import crc8_autosar as crc8
res = {"pass": 0, "fail": 0}
def check(ok, what):
    res["pass" if ok else "fail"] += 1
    print(("  ok: " if ok else "  FAIL: ") + what)
def events(name, ch):
    out = []
    try:
        for line in open(f"{tmp}/{name}.{ch}.jsonl", errors="replace"):
            try:
                out.append(json.loads(line))
            except ValueError:
                pass
    except OSError:
        pass
    return out
def sto(name):
    """(time, cob, data) of the STO frames on the bus."""
    out = []
    for line in open(f"{tmp}/{name}.bus"):
        f = line.split()
        if len(f) < 3 or "#" not in f[2]:
            continue
        cob, data = f[2].split("#", 1)
        if int(cob, 16) in (0x101, 0x102):
            out.append((float(f[0].strip("()")), int(cob, 16), bytes.fromhex(data)))
    return out
def valid_half(cob, d):
    if len(d) != 4:
        return False
    n = d if cob == 0x101 else bytes(~b & 0xFF for b in d)
    return crc8(bytes([0x01, 0x01]) + n[:3]) == n[3]

# boot
for ch, cob in (("a", 0x101), ("b", 0x102)):
    ev = events("boot", ch)
    start = [e for e in ev if e.get("event") == "start"]
    check(bool(start) and f"0x{start[0].get('number', 0):08X}" == signature.upper().replace("0X", "0x"),
          f"boot: channel {ch.upper()} logs its start event with the cell's signature {signature}"
          + ("" if start else " (no start event)"))
    halves = [(t, d) for t, c, d in sto("boot") if c == cob]
    plain = [d if cob == 0x101 else bytes(~b & 0xFF for b in d) for _, d in halves]
    check(len(halves) >= 20 and all(valid_half(cob, d) for _, d in halves)
          and all(p[0] == 0x00 and p[1] == 3 for p in plain),
          f"boot: channel {ch.upper()} sends its STO half as torque off in start-up (0x00, state 3): "
          f"{len(halves)} halves")
# the bad images
for name, fault in (("flipped_byte", "param_crc"), ("wrong_version", "param_version"),
                    ("absent", "param_missing")):
    ev = events(name, "a")
    faults = [e for e in ev if e.get("event") == "fault"]
    check(any(e.get("check") == fault for e in faults),
          f"{name}: channel A names {fault} on its UART"
          + (f" (got {[e.get('check') for e in faults][:3]})" if not any(e.get("check") == fault for e in faults) else ""))
    check(not any(e.get("event") == "start" for e in ev), f"{name}: channel A does not start its engine")
    halves = [d for t, c, d in sto(name) if c == 0x101]
    check(not any(len(d) == 4 and d[0] == 0xA5 for d in halves) and not halves,
          f"{name}: channel A sends no STO half (the drive holds no pair: torque off): {len(halves)} frames")
# two channels on different cells
for ch, cob in (("a", 0x101), ("b", 0x102)):
    ev = events("other_cell", ch)
    check(any(e.get("event") == "fault" and e.get("check") == "signature" for e in ev),
          f"other_cell: channel {ch.upper()} latches the signature fault")
    plain = [d if cob == 0x101 else bytes(~b & 0xFF for b in d) for t, c, d in sto("other_cell") if c == cob]
    # The fault latches when a channel first sees the other's verdict of
    # the same cycle: from then on, and never before, torque off in fault.
    last = plain[-10:]
    check(len(last) == 10 and all(p[0] == 0x00 and p[1] == 2 for p in last)
          and not any(p[0] == 0xA5 for p in plain),
          f"other_cell: channel {ch.upper()} never permits torque and ends in fault (0x00, state 2)")
print(f"RESULT {res['pass']} {res['fail']}")
PY
sed '/^RESULT /d' "$tmp/checks.out"
read -r _ p f < <(grep '^RESULT ' "$tmp/checks.out") || { p=0; f=1; echo "  FAIL: the analysis did not finish"; }
passed=$((passed + p))
failed=$((failed + f))
finish
