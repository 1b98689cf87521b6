#!/usr/bin/env bash
# Smoke test of build/bin/can-inject on real vcan, run from the repository
# root inside the guest (or on a host with vcan):
#   scripts/with-vcan bash tests/inject/smoke_vcan.sh [BUILD_DIR]
#
# Creates vcan2 when missing (root in the guest), starts
#   can-inject --robot vcan2 --plc vcan0 --log LOG drop:0x103@0
#              flip:0x105:0:0@0 delay:0x109:50@0 error-frame:busoff@0.3
#              error-frame:restarted@0.4
# (one-frame faults, so the checks do not depend on the guest's timing),
# records both interfaces with candump -L (vcan0 once with an error mask, once
# without), sends frames with cansend on vcan2 and vcan0 after the error
# frames, stops the injector with SIGTERM, and checks:
#   - forwarding both ways: 107#AABB reaches vcan0 once, 101#A5000700 sent
#     on vcan0 reaches vcan2, and nothing is echoed back to its own side;
#   - the first 0x103 frame is dropped, the second forwarded;
#   - the first 0x105 frame arrives with bit 0 of byte 0 flipped, the second
#     unchanged;
#   - the 0x109 frame arrives 50 ms (and less than 250 ms) later on vcan0;
#   - the error frames written by the injector's raw socket on vcan0 reach a
#     socket with an error mask (candump vcan0,0:0,#FFFFFFFF) and not one
#     without; forwarding goes on after the bus-off error frame;
#   - the log: JSON lines, a start record first and a stop record last, the
#     drop logged once with frames = 1 and a realtime stamp within 100 ms of
#     candump's stamp of the dropped frame; the stop counters;
#   - exit status 0 on SIGTERM; 2 for bad arguments; 1 for a missing interface.
# Ends with "smoke_vcan.sh: N passed, M failed"; exit status 0 only if M = 0.
# SMOKE_KEEP=1 keeps the work directory and prints its path.
set -uo pipefail

build=${1:-build}
inj=$build/bin/can-inject
py=/usr/bin/python3
[ -x "$py" ] || py=python3

passed=0
failed=0
pass() { passed=$((passed + 1)); echo "  ok: $1"; }
fail() { failed=$((failed + 1)); echo "  FAIL: $1"; }
check() {  # check DESCRIPTION COMMAND...
  local what=$1
  shift
  if "$@"; then pass "$what"; else fail "$what"; fi
}
finish() {
  echo "smoke_vcan.sh: $passed passed, $failed failed"
  [ "$failed" -eq 0 ]
  exit
}

if [ ! -x "$inj" ]; then
  fail "$inj is not built (make all)"
  finish
fi
work=$(mktemp -d)
pids=()
cleanup() {
  local p
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  if [ "${SMOKE_KEEP:-0}" = 1 ]; then echo "smoke_vcan.sh: kept $work"; else rm -rf "$work"; fi
}
trap cleanup EXIT

if ! ip link show dev vcan2 >/dev/null 2>&1; then
  ip link add dev vcan2 type vcan && ip link set dev vcan2 up ||
    { fail "cannot create vcan2 (root needed)"; finish; }
fi
for i in vcan0 vcan2; do
  ip link show dev "$i" 2>/dev/null | grep -q UP || { fail "$i is not up"; finish; }
done

# Arguments and interfaces, without traffic.
"$inj" --robot vcan2 --plc vcan2 >/dev/null 2>"$work/usage.err"
check "two equal interfaces: exit 2 with a message" \
  test $? -eq 2 -a -s "$work/usage.err"
"$inj" --robot vcan2 --plc vcan0 drop:0x103 >/dev/null 2>"$work/usage.err"
check "a bad fault word: exit 2 naming it" \
  grep -q "fault 'drop:0x103': no @START" "$work/usage.err"
"$inj" --robot vcan9 --plc vcan0 >/dev/null 2>"$work/open.err"
check "a missing interface: exit 1 with a message" \
  test $? -eq 1 -a -s "$work/open.err"

# The run.
candump -L vcan0,0:0,#FFFFFFFF vcan2 >"$work/bus.log" 2>"$work/candump.err" &
pids+=($!)
candump -L vcan0 >"$work/plain.log" 2>>"$work/candump.err" &
pids+=($!)
"$inj" --robot vcan2 --plc vcan0 --log "$work/inject.jsonl" \
  drop:0x103@0 flip:0x105:0:0@0 delay:0x109:50@0 \
  error-frame:busoff@0.3 error-frame:restarted@0.4 2>"$work/inject.err" &
inj_pid=$!
pids+=("$inj_pid")
for _ in $(seq 50); do
  [ -s "$work/inject.jsonl" ] && break
  sleep 0.1
done
sleep 0.6  # past the error frames
cansend vcan2 103#01
cansend vcan2 103#02
cansend vcan2 105#00
cansend vcan2 105#00
cansend vcan2 107#AABB
cansend vcan2 109#CC
cansend vcan0 101#A5000700
sleep 0.4
kill -TERM "$inj_pid"
wait "$inj_pid"
rc=$?
check "can-inject exits 0 on SIGTERM" test "$rc" -eq 0
sleep 0.2
for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
wait 2>/dev/null
pids=()
[ -s "$work/inject.err" ] && sed 's/^/  can-inject: /' "$work/inject.err"

# The checks on the recordings and the log, one line "ok|FAIL: what" each.
"$py" - "$work" <<'PY' >"$work/checks.txt"
import json, sys
work = sys.argv[1]

def frames(path):
    out = []
    for line in open(path):
        parts = line.split()
        if len(parts) == 3 and parts[0].startswith("("):
            out.append((float(parts[0][1:-1]), parts[1], parts[2]))
    return out

bus = frames(f"{work}/bus.log")
plain = frames(f"{work}/plain.log")
on = lambda iface: [(t, f) for t, i, f in bus if i == iface]
v0, v2 = on("vcan0"), on("vcan2")
ids = lambda fs, cob: [f for _, f in fs if f.split("#")[0] == cob]

def check(what, ok):
    print(("ok: " if ok else "FAIL: ") + what)

check("107#AABB is forwarded to vcan0 once", ids(v0, "107") == ["107#AABB"])
check("nothing is echoed back: vcan2 has its own 107#AABB once", ids(v2, "107") == ["107#AABB"])
check("101#A5000700 from vcan0 reaches vcan2 (plc -> robot)", ids(v2, "101") == ["101#A5000700"])
check("drop: the first 0x103 frame is dropped, the second forwarded",
      ids(v0, "103") == ["103#02"])
check("flip: bit 0 of byte 0 of the first 0x105 frame is flipped, the second is not",
      ids(v0, "105") == ["105#01", "105#00"])
t_sent = [t for t, f in v2 if f == "109#CC"]
t_recv = [t for t, f in v0 if f == "109#CC"]
lag = (t_recv[0] - t_sent[0]) if t_sent and t_recv else None
check(f"delay: 109#CC arrives 50 ms later (lag {lag if lag is None else round(lag * 1000, 1)} ms)",
      lag is not None and 0.050 <= lag < 0.250)
errs = [f for _, f in v0 if f.startswith("2000")]
check(f"error frames reach a socket with an error mask ({errs})",
      errs == ["20000040#0000000000000000", "20000100#0000000000000000"])
check("error frames do not reach a socket without one",
      not [f for _, i, f in plain if f.startswith("2000")])

try:
    log = [json.loads(line) for line in open(f"{work}/inject.jsonl")]
except Exception as e:  # noqa: BLE001
    log = []
    print(f"FAIL: the log is JSON lines ({e})")
check("the log starts with a start record and ends with a stop record",
      len(log) >= 2 and log[0]["fault"] == "start" and log[-1]["fault"] == "stop")
keys = {"t_mono_us", "t_real_us", "fault", "cob_id", "detail", "frames"}
check("every log line has the documented keys", all(keys <= set(e) for e in log))
drops = [e for e in log if e["fault"] == "drop"]
t_dropped = [t for t, f in v2 if f == "103#01"]
check("the drop is logged once, 0x103, frames 1",
      len(drops) == 1 and drops[0]["cob_id"] == "0x103" and drops[0]["frames"] == 1)
if drops and t_dropped:
    d = drops[0]["t_real_us"] / 1e6 - t_dropped[0]
    check(f"the drop's t_real_us matches candump's stamp ({d * 1000:.1f} ms)", abs(d) < 0.1)
else:
    check("the drop's t_real_us matches candump's stamp (no drop or no frame)", False)
kinds = sorted(e["fault"] for e in log[1:-1])
check(f"one entry per injection event ({kinds})",
      kinds == ["delay", "drop", "error-frame", "error-frame", "flip"])
stop = log[-1] if log else {}
want = {"forwarded_robot_to_plc": 5, "forwarded_plc_to_robot": 1, "dropped": 1,
        "modified": 1, "delayed": 1, "error_frames_sent": 2, "send_failed_plc": 0,
        "send_failed_robot": 0}
got = {k: stop.get(k) for k in want}
check(f"the stop record's counters ({got})", got == want)
PY
while IFS= read -r line; do
  case $line in
    ok:*) pass "${line#ok: }" ;;
    *) fail "${line#FAIL: }" ;;
  esac
done <"$work/checks.txt"
[ -s "$work/checks.txt" ] || fail "the checks did not run"
finish
