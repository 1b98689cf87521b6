#!/usr/bin/env bash
# End-to-end test of the two PLC channel processes on real vcan, driven by the
# third-party producer tests/thirdparty/icd_producer.py (written from
# can_protocol/ICD.md alone). Run from the repository root, inside the guest:
#   scripts/with-vcan bash tests/vcan/e2e_plc.sh BUILD_DIR
#
# Starts `BUILD_DIR/bin/plc --channel a|b --config config/ga_ol.toml --field
# vcan0 --link vcan1 --events ...` and `candump -L vcan0 vcan1`, then plays:
#   run 1: hold 0.5 s (enabling released), enabling middle 0.1 s, reset pulse
#          (5 cycles), 0.1 s, safe motion 1.4 s (joint 1 ramped to 40 deg/s at
#          100 deg/s^2, i.e. 0.4 s ramp + 1 s at 40 deg/s: TCP 0.96 m/s),
#          over-speed 0.5 s (ramp towards 70 deg/s at 100 deg/s^2: the limit
#          54.22 deg/s = 1.30 m/s TCP is crossed after ~0.14 s; 100 deg/s^2
#          stays below the derived 154.9 deg/s^2 acceleration bound), hold 0.3 s;
#   run 2: the producer restarted with the next counter and the same joint-1
#          position (no counter or position jump), enabling 0.4 s, reset pulse,
#          0.1 s, safe motion at -40 deg/s (back towards q = 0: joint 1 stays
#          inside its +-170 deg); 1.0 s into it channel B gets kill -9; the
#          motion goes on ~1 s, then channel A gets SIGTERM.
# Checks, from the STO frames the producer received (kernel timestamps) and
# the decision cycle each one names (byte 2 = the encoder counter):
#   a. every STO frame deciding on a cycle before the reset pulse says 0x00,
#      state 3 (start-up), and a valid pair comes for at least 80 % of the
#      cycles of the second half of the hold before the reset;
#   b. from 3 cycles after the reset until the first over-speed cycle: a valid
#      0xA5 / state 0 pair for at least 95 % of the cycles, no valid
#      torque-off pair, and no pair a drive rejects for its counter;
#   c. the first 0x00 / state 1 pair decides on the first cycle whose joint-1
#      speed exceeds the limit (an earlier trip, e.g. by the acceleration
#      check, is reported and passes only if it is at or before that cycle);
#      the trip stays latched to the end of run 1;
#   d. run 2 reaches 0xA5 / state 0 again before the kill, and no valid 0xA5
#      pair arrives later than kill time + SCT (10 ms) + 8 ms slack (two
#      cycles, for the guest's HZ=100 timers); channel A's own reaction is
#      reported;
#   e. channel A exits 0 on SIGTERM and its last STO frame says 0x00; the
#      candump log is kept at $E2E_LOG when that is set (for plc-replay).
# A valid pair: 0x101 and 0x102 within SRVT (cycle.srvt_ms, 2 ms), DLC 4, bytes inverted,
# CRC-8/AUTOSAR right, the counter the last pair's + 1 (any after SCT
# without an accepted one), state <= 3; during safe motion no pair may have a wrong counter. Numbers (cycles, latencies) are printed.
#
# Scheduling: the guest has one CPU and the PLC runs at SCHED_FIFO. The
# producer stands for the drives and the handle, which have CPUs of their
# own, so its cycle loop runs at SCHED_FIFO 90 (above the PLC; set by the
# producer after its start-up, --rt-priority) when that is allowed; candump is
# a bystander: niced, with a 16 MB receive buffer so that it may lag but not
# drop (-d: drops are reported and fail the test).
#
# Ends with "e2e_plc.sh: N passed, M failed"; exit status 0 only if M = 0.
# Environment: E2E_LOG=FILE keeps the candump log; E2E_KEEP=1 keeps the work
# directory (all logs) and prints its path; E2E_CONFIG=FILE runs the PLC on
# another configuration (period, SCT and SRVT are read from its [cycle]; the
# scenario's speeds assume the shipped cell); E2E_PYTHON=INTERPRETER;
# E2E_CHANNEL_A, E2E_CHANNEL_B = linux (default: the plc process) or flashed
# (the channel's firmware image in QEMU, scripts/target-run: a kill of it is
# power off for that MCU, and its SIGTERM too: the image has no shutdown).
set -uo pipefail

build=${1:?usage: scripts/with-vcan bash tests/vcan/e2e_plc.sh BUILD_DIR}
plc=$build/bin/plc
producer=tests/thirdparty/icd_producer.py
config=${E2E_CONFIG:-config/ga_ol.toml}
cycle_value() {  # cycle_value KEY: an integer of the [cycle] table
  sed -n '/^\[cycle\]/,/^\[/{s/^'"$1"' *= *\([0-9]*\).*/\1/p}' "$config" | head -n 1
}
period_ms=$(cycle_value period_ms)
sct_ms=$(cycle_value sct_ms)
srvt_ms=$(cycle_value srvt_ms)

# The pyenv shim on PATH costs ~3 s per start in the guest; the system
# interpreter has the same stdlib socket with AF_CAN.
py=${E2E_PYTHON:-}
if [ -z "$py" ]; then
  if [ -x /usr/bin/python3 ]; then py=/usr/bin/python3; else py=python3; fi
fi

passed=0
failed=0
pass() { passed=$((passed + 1)); echo "  ok: $1"; }
fail() { failed=$((failed + 1)); echo "  FAIL: $1"; }
finish() {
  echo "e2e_plc.sh: $passed passed, $failed failed"
  [ "$failed" -eq 0 ]
  exit
}

if [ ! -f "$producer" ] || [ ! -f "$config" ]; then
  echo "e2e_plc.sh: run from the repository root" >&2
  exit 2
fi
for n in vcan0 vcan1; do
  if ! ip link show dev "$n" 2>/dev/null | grep -q 'UP'; then
    echo "e2e_plc.sh: $n is not up; run it as: scripts/with-vcan bash $0 $build" >&2
    exit 2
  fi
done
if [ -z "$period_ms" ] || [ -z "$sct_ms" ] || [ -z "$srvt_ms" ]; then
  echo "e2e_plc.sh: no cycle.period_ms, sct_ms or srvt_ms in $config" >&2
  exit 2
fi
rt=()
rt_kill=()
if chrt -f 90 true 2>/dev/null; then rt=(--rt-priority 90); rt_kill=(chrt -f 95); fi
if [ ! -x "$plc" ]; then
  fail "$plc not built"
  finish
fi

kind_a=${E2E_CHANNEL_A:-linux}
kind_b=${E2E_CHANNEL_B:-linux}
for k in "$kind_a" "$kind_b"; do
  case "$k" in
    linux|flashed) ;;
    *) echo "e2e_plc.sh: E2E_CHANNEL_A/B must be linux or flashed, not '$k'" >&2; exit 2 ;;
  esac
done

tmp=$(mktemp -d)
pids=()
cleanup() {
  local p
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  if [ "${E2E_KEEP:-}" = 1 ]; then echo "e2e_plc.sh: logs kept in $tmp" >&2; else rm -rf "$tmp"; fi
}
trap cleanup EXIT

alive() { kill -0 "$1" 2>/dev/null; }
tailof() { [ -s "$1" ] && sed "s|^|    $(basename "$1") \| |" "$1" | tail -n 20; }

echo "config $config: period $period_ms ms, SCT $sct_ms ms, SRVT $srvt_ms ms; producer at ${rt[*]:-no real-time priority}"
nice -n 10 candump -L -d -r 16777216 vcan0 vcan1 >"$tmp/bus.log" 2>"$tmp/candump.err" &
cd_pid=$!
pids+=("$cd_pid")
sleep 0.2

start_channel() {  # start_channel a|b linux|flashed: the channel in the background
  if [ "$2" = flashed ]; then
    scripts/target-run --channel "$1" --cell "$config" --build "$build" --events "$tmp/$1.jsonl" \
      >"$tmp/$1.out" 2>"$tmp/$1.err" &
  else
    "$plc" --channel "$1" --config "$config" --field vcan0 --link vcan1 --events "$tmp/$1.jsonl" \
      >"$tmp/$1.out" 2>"$tmp/$1.err" &
  fi
}
start_channel a "$kind_a"
pid_a=$!
pids+=("$pid_a")
start_channel b "$kind_b"
pid_b=$!
pids+=("$pid_b")
sleep 0.5
scripts/wait-started 20 "$tmp/a.jsonl" "$tmp/b.jsonl"
if alive "$pid_a" && alive "$pid_b"; then
  pass "both channels are running (A $kind_a, B $kind_b)"
else
  fail "a channel process died at start-up"
  tailof "$tmp/a.err"; tailof "$tmp/b.err"
  finish
fi

# ---------------------------------------------------------------- run 1
echo "run 1: start-up, reset, safe motion, over-speed"
"$py" "$producer" "${rt[@]}" --iface vcan0 --period-ms "$period_ms" \
  --scenario "hold:0.5s,enable:0.1s,reset:5,enable:0.1s,move:1.4s:40,overspeed:0.5s:70,hold:0.3s" \
  --sto-log "$tmp/sto1.log" --sent-log "$tmp/sent1.log" >"$tmp/run1.out" 2>"$tmp/run1.err"
rc1=$?
sed 's/^/    /' "$tmp/run1.out"
if [ "$rc1" -ne 0 ]; then fail "producer run 1 exited $rc1"; tailof "$tmp/run1.err"; finish; fi
end1=$(grep '^end ' "$tmp/run1.out")
next_counter=$(sed -n 's/.* next_counter=\([0-9]*\).*/\1/p' <<<"$end1")
q1=$(sed -n 's/.* q1_urad=\(-\{0,1\}[0-9]*\).*/\1/p' <<<"$end1")

# ---------------------------------------------------------------- run 2
echo "run 2: restart, reset, safe motion, kill -9 channel B"
# The killer runs at SCHED_FIFO 95 (when chrt works), above the PLC, which at
# its own SCHED_FIFO would otherwise delay it by whole seconds in the guest. It
# uses bash builtins only (a fork costs tens of ms in the guest, at a priority
# that stops everything): it rereads the producer's output every
# 50 ms until the motion starts, waits 1.0 s more, reads the time and kills.
# Its sleeps are "read -t" on a pipe nobody writes (no fork, and no FIFO in a
# file system: QEMU's virtio-9p root refuses special files).
"${rt_kill[@]}" bash -c '
  exec 9<> <(:)
  to_us() { local s=${1%.*} f=${1#*.}000000; us=$((10#$s * 1000000 + 10#${f:0:6})); }
  start=
  for _ in {1..200}; do  # up to 10 s for the producer to start and reach the motion
    while read -r tag name rest; do
      [ "$tag $name" = "phase name=move" ] && { start=${rest##*t=}; start=${start%% *}; }
    done <"$1"
    [ -n "$start" ] && break
    read -r -t 0.05 -u 9 _
  done
  [ -n "$start" ] || start=$EPOCHREALTIME
  to_us "$start"; wait_us=$((us + 1000000))
  to_us "$EPOCHREALTIME"; wait_us=$((wait_us - us))
  if [ "$wait_us" -gt 0 ]; then
    printf -v secs "%d.%06d" $((wait_us / 1000000)) $((wait_us % 1000000))
    read -r -t "$secs" -u 9 _
  fi
  t=$EPOCHREALTIME
  kill -9 "$2"
  echo "$t $EPOCHREALTIME"' killer "$tmp/run2.out" "$pid_b" >"$tmp/kill.out" &
killer=$!
pids+=("$killer")
"$py" "$producer" "${rt[@]}" --iface vcan0 --period-ms "$period_ms" \
  --scenario "enable:0.4s,reset:5,enable:0.1s,move:2.0s:-40" \
  --start-counter "$next_counter" --start-q1-urad "$q1" \
  --sto-log "$tmp/sto2.log" --sent-log "$tmp/sent2.log" >"$tmp/run2.out" 2>"$tmp/run2.err" &
prod2=$!
pids+=("$prod2")
exec 3>&2 2>/dev/null  # no "Killed" notice from bash when channel B is reaped
wait "$killer"
read -r t_kill t_kill_done <"$tmp/kill.out"
wait "$pid_b"
rc_b=$?
exec 2>&3 3>&-
wait "$prod2"
rc2=$?
sed 's/^/    /' "$tmp/run2.out"
[ "$rc2" -eq 0 ] || { fail "producer run 2 exited $rc2"; tailof "$tmp/run2.err"; }
echo "  channel B killed at $t_kill (kill(2) returned $(awk "BEGIN{printf \"%.1f\", ($t_kill_done-$t_kill)*1000}") ms later), exit status $rc_b"

# Channel A alone: SIGTERM must end it with status 0 after a safe torque off.
t_term=$EPOCHREALTIME
kill -TERM "$pid_a"
rc_a=124
for _ in $(seq 40); do alive "$pid_a" || break; sleep 0.05; done
if alive "$pid_a"; then kill -9 "$pid_a"; fi
wait "$pid_a" 2>/dev/null
rc_a=$?
# candump may lag behind (niced); let it drain its receive buffer first.
size=-1
for _ in $(seq 50); do
  sleep 0.2
  new_size=$(stat -c %s "$tmp/bus.log")
  [ "$new_size" = "$size" ] && break
  size=$new_size
done
kill "$cd_pid" 2>/dev/null
wait "$cd_pid" 2>/dev/null

# ---------------------------------------------------------------- checks
"$py" - "$tmp" "$t_kill" "$t_term" "$period_ms" "$sct_ms" "$srvt_ms" "$kind_a" <<'EOF' >"$tmp/checks.out"
import sys
tmp = sys.argv[1]
t_kill, t_term, period_ms, sct_ms, srvt_ms = map(float, sys.argv[2:7])
kind_a = sys.argv[7]
T, SCT, SRVT = period_ms / 1000, sct_ms / 1000, srvt_ms / 1000
SLACK = 2 * T  # two cycles (8 ms at 4 ms) for the guest's coarse timers
res = {"pass": 0, "fail": 0}

def check(ok, what):
    res["pass" if ok else "fail"] += 1
    print(("  ok: " if ok else "  FAIL: ") + what)

def note(what):
    print("  note: " + what)

sys.path.insert(0, "tests/thirdparty")
from icd_producer import crc8_autosar as crc8  # the ICD's CRC, written from the ICD alone


def producer_out(path):
    phases, over, end = [], None, None
    for line in open(path):
        tag, *kv = line.split()
        d = dict(x.split("=", 1) for x in kv)
        if tag == "phase":
            phases.append((d["name"], int(d["cycle"]), float(d["t"])))
        elif tag == "overspeed":
            over = (int(d["cycle"]), int(d["counter"]), float(d["t"]))
        elif tag == "end":
            end = d
    return phases, over, end

def sto_frames(path):
    out = []
    for line in open(path):
        t, cob, data, cyc = line.split()
        out.append((float(t), int(cob, 16), bytes.fromhex(data), int(cyc)))
    return out

def pairs_of(frames):
    """Valid pairs (rules 1-5, state <= 3) as (t of the later half, normal
    bytes, cycle), the number of normal halves whose partner came later than
    SRVT, and the pairs a drive rejects for their counter (as the first)."""
    normals = [f for f in frames if f[1] == 0x101]
    inverted = [f for f in frames if f[1] == 0x102]
    used, pairs, late = set(), [], 0
    for tn, _, dn, cn in normals:
        best, far = None, False
        for k, (ti, _, di, ci) in enumerate(inverted):
            if k in used or ti < tn - 0.1:
                continue
            if ti > tn + 0.1:
                break
            if len(dn) == 4 and len(di) == 4 and all(a == (~b & 0xFF) for a, b in zip(dn, di)):
                if abs(ti - tn) <= SRVT + 1e-7:
                    best = k
                    break
                far = True  # a partner exists, but further than SRVT away
        if best is None:
            late += far
            continue
        used.add(best)
        ti = inverted[best][0]
        if crc8(bytes([0x01, 0x01]) + dn[:3]) == dn[3]:
            pairs.append((max(tn, ti), dn, cn))
    # Rule 5 as a drive keeps it: the counter is the last pair's + 1 (any
    # counter first, and again once SCT has passed without an accepted pair);
    # a pair with a wrong counter does not move the sequence, one with an
    # undefined state byte moves it but is not accepted (nor restarts SCT),
    # as the project's receiver does.
    pairs.sort(key=lambda p: p[0])
    taken, last, last_t, wrong_counter = [], None, None, []
    for t, d, c in pairs:
        if last_t is not None and t - last_t > SCT:
            last = None
        if last is not None and d[2] != (last + 1) % 256:
            wrong_counter.append((t, d, c))
            continue
        last = d[2]
        if d[1] <= 3:
            last_t = t
            taken.append((t, d, c))
    return taken, late, wrong_counter

def lag_info(sent_path, frames):
    """Median and 90th percentile of (STO half received) - (its decision cycle sent)."""
    sent = {}
    for line in open(sent_path):
        t, cyc, _, _ = line.split(maxsplit=3)
        sent.setdefault(int(cyc), float(t))
    lags = sorted(t - sent[c] for t, _, _, c in frames if c in sent)
    if not lags:
        return "no STO half decided on a cycle of this run"
    return (f"STO halves {len(lags)}, decided {(lags[len(lags) // 2]) * 1000:.1f} ms (median), "
            f"{lags[int(len(lags) * 0.9)] * 1000:.1f} ms (90 %) after their cycle was sent")

def desc(d):
    return f"{d[0]:02X}/state {d[1]}"

# ------------------------------------------------------------ run 1
ph1, over1, end1 = producer_out(f"{tmp}/run1.out")
fr1 = sto_frames(f"{tmp}/sto1.log")
p1, late1, counter1 = pairs_of(fr1)
cycles1 = int(end1["cycles"])
start = {}
for name, cyc, t in ph1:
    start.setdefault(name, (cyc, t))
reset1 = start["reset"][0]
n101 = sum(1 for f in fr1 if f[1] == 0x101)
n102 = sum(1 for f in fr1 if f[1] == 0x102)
print(f"run 1: {cycles1} cycles sent, {n101} x 0x101 and {n102} x 0x102 received, "
      f"{len(p1)} valid pairs ({late1} normal halves whose partner came later than SRVT, "
      f"{len(counter1)} pairs with a wrong counter)")
print("  " + lag_info(f"{tmp}/sent1.log", fr1))

# a. before the reset
before = [f for f in fr1 if f[3] < reset1]
bad = [f for f in before if f[2][:2] != (b"\x00\x03" if f[1] == 0x101 else b"\xff\xfc")]
check(not bad and bool(before), f"a. before the reset (cycles < {reset1}): all {len(before)} STO halves say 00/state 3"
      + (f"; first exception: {bad[0][1]:03X}#{bad[0][2].hex().upper()} at cycle {bad[0][3]}" if bad else ""))
# The PLC may need a few cycles to take up the producer: count the second half.
half = reset1 // 2
pb = {c for _, d, c in p1 if half <= c < reset1}
check(len(pb) >= 0.8 * (reset1 - half),
      f"a. valid pairs for {len(pb)} of the {reset1 - half} cycles {half}..{reset1 - 1} before the reset (>= 80 %)")

# b. safe motion
over_cycle = over1[0] if over1 else cycles1
lo, hi = reset1 + 3, over_cycle
win = hi - lo
run_ok = {c for _, d, c in p1 if lo <= c < hi and d[0] == 0xA5 and d[1] == 0}
stops = [(t, d, c) for t, d, c in p1 if lo <= c < hi and d[0] != 0xA5]
first_run = min((c for _, d, c in p1 if d[0] == 0xA5 and d[1] == 0), default=None)
print(f"  first A5/state 0 pair decides on cycle {first_run} (reset pulse from cycle {reset1})")
check(len(run_ok) >= 0.95 * win, f"b. safe motion (cycles {lo}..{hi - 1}): A5/state 0 pairs for {len(run_ok)} of {win} cycles (>= 95 %)")
check(not stops, f"b. no torque-off pair during safe motion"
      + (f"; first: {desc(stops[0][1])} on cycle {stops[0][2]}" if stops else ""))
skips = [(t, d, c) for t, d, c in counter1 if lo <= c < hi]
check(not skips, "b. no pair with a wrong counter during safe motion"
      + (f"; first: counter {skips[0][1][2]} on cycle {skips[0][2]}" if skips else ""))

# c. over-speed
check(over1 is not None, "c. the producer reported its first over-speed cycle")
if over1 and first_run is None:
    check(False, "c. over-speed not judged: the PLC never permitted torque in run 1")
elif over1:
    oc, octr, ot = over1
    trips = [(t, d, c) for t, d, c in p1 if c > first_run and d[0] != 0xA5]
    if not trips:
        check(False, "c. no torque-off pair after the over-speed")
    else:
        t, d, c = trips[0]
        print(f"  first over-speed cycle {oc} (counter {octr}, sent at {ot:.6f}); first torque-off pair "
              f"{desc(d)} counter {d[2]} = cycle {c}, complete at {t:.6f}: {(t - ot) * 1000:.1f} ms after the "
              f"violating frames were sent, {c - oc:+d} cycles")
        if c < oc:
            note(f"torque went off {oc - c} cycles before the first over-speed cycle: another cause "
                 "(the acceleration check?) came first; the PLC's events file names it")
        check(d[0] == 0x00 and d[1] == 1, f"c. the first torque-off pair is 00/state 1 (got {desc(d)})")
        check(c <= oc and (c != oc or d[2] == octr),
              f"c. it decides on the first over-speed cycle or earlier: counter {d[2]}, first over-speed counter {octr}")
        after = [(t2, d2, c2) for t2, d2, c2 in p1 if c2 > c and d2[0] == 0xA5]
        check(not after, "c. the trip stays latched until the end of run 1"
              + (f"; A5 again on cycle {after[0][2]}" if after else ""))

# ------------------------------------------------------------ run 2
ph2, _, end2 = producer_out(f"{tmp}/run2.out")
fr2 = sto_frames(f"{tmp}/sto2.log")
p2, late2, counter2 = pairs_of(fr2)
cycles2 = int(end2["cycles"])
reset2 = [c for n, c, _ in ph2 if n == "reset"][0]
n101 = sum(1 for f in fr2 if f[1] == 0x101)
n102 = sum(1 for f in fr2 if f[1] == 0x102)
print(f"run 2: {cycles2} cycles sent, {n101} x 0x101 and {n102} x 0x102 received, "
      f"{len(p2)} valid pairs ({late2} normal halves whose partner came later than SRVT, "
      f"{len(counter2)} pairs with a wrong counter)")
print("  " + lag_info(f"{tmp}/sent2.log", fr2))
first2 = [(t, d, c) for t, d, c in p2 if c >= 0][:1]
if first2:
    print(f"  first pair of run 2: {desc(first2[0][1])} on cycle {first2[0][2]}")
run2 = [(t, d, c) for t, d, c in p2 if d[0] == 0xA5 and d[1] == 0]
pre = [x for x in run2 if t_kill - 0.5 <= x[0] <= t_kill]
check(len(pre) >= 0.8 * 0.5 / T, f"d. before the kill: {len(pre)} A5/state 0 pairs in the last 0.5 s (>= 80 % of {0.5 / T:.0f} cycles)")
last_a5 = max((t for t, d, c in run2), default=None)
if last_a5 is not None:
    dt = (last_a5 - t_kill) * 1000
    print(f"  last valid A5 pair at kill {dt:+.1f} ms; the drive's torque off (that pair + SCT) at kill {dt + SCT * 1000:+.1f} ms")
    check(last_a5 <= t_kill + SCT + SLACK,
          f"d. no valid A5 pair later than kill + SCT {SCT * 1000:.0f} ms + {SLACK * 1000:.0f} ms slack (last at {dt:+.1f} ms)")
else:
    check(False, "d. no valid A5 pair at all in run 2")
after_kill = [f for f in fr2 if f[0] > t_kill]
a_after = [f for f in after_kill if f[1] == 0x101]
b_after = [f for f in after_kill if f[1] == 0x102]
print(f"  after the kill: {len(a_after)} x 0x101, {len(b_after)} x 0x102"
      + (f" (last 0x102 at kill +{(b_after[-1][0] - t_kill) * 1000:.1f} ms)" if b_after else ""))
a_off = [f for f in a_after if f[2][0] != 0xA5]
a_on = [f for f in a_after if f[2][0] == 0xA5]
if a_off:
    note(f"channel A alone: first 0x101 torque-off frame {a_off[0][2].hex().upper()} at kill "
         f"+{(a_off[0][0] - t_kill) * 1000:.1f} ms; {len(a_on)} x 0x101 with A5 after the kill"
         + (f", the last at kill +{(a_on[-1][0] - t_kill) * 1000:.1f} ms" if a_on else ""))
else:
    note(f"channel A alone never switched its 0x101 frame to torque off ({len(a_on)} x A5 after the kill)")

# ------------------------------------------------------------ bus log
bus = []
for line in open(f"{tmp}/bus.log"):
    if not line.startswith("("):
        continue
    ts, iface, frame = line.split()
    cob, data = frame.split("#", 1)
    bus.append((float(ts[1:-1]), iface, int(cob, 16), data))
fa = [b for b in bus if b[1] == "vcan0" and b[2] == 0x101]
# A process answers SIGTERM with a last torque-off half; a flashed channel
# is powered off by it: its last half (before) must say torque off.
after_term = kind_a == "linux"
check(bool(fa) and fa[-1][3][:2] == "00" and (fa[-1][0] >= t_term or not after_term),
      "e. channel A's last STO frame" + (", after SIGTERM," if after_term else "") + " says torque off"
      + (f" ({fa[-1][3]} at SIGTERM +{(fa[-1][0] - t_term) * 1000:.1f} ms)" if fa else ""))
link = sum(1 for b in bus if b[1] == "vcan1")
print(f"bus log: {len(bus)} frames ({link} on vcan1)")
# A compact timeline of what each channel's half said on the bus (both runs
# and the gap): a line whenever channel A's or channel B's command/state changes.
t0 = bus[0][0] if bus else 0
cur = {0x101: "--", 0x102: "--"}
seg, lines = None, []
for t, iface, cob, data in bus:
    if iface != "vcan0" or cob not in (0x101, 0x102) or len(data) < 4:
        continue
    b0, b1 = int(data[0:2], 16), int(data[2:4], 16)
    if cob == 0x102:
        b0, b1 = ~b0 & 0xFF, ~b1 & 0xFF
    cur[cob] = f"{b0:02X}/{b1}"
    key = (cur[0x101], cur[0x102])
    if key != seg:
        lines.append(f"    +{t - t0:8.3f} s  A {key[0]:>6}  B {key[1]:>6}")
        seg = key
print("STO halves on vcan0 (command/state, B's de-inverted), at each change:")
print("\n".join(lines[:60]) + (f"\n    ... {len(lines) - 60} more changes" if len(lines) > 60 else ""))
drops = [l.strip() for l in open(f"{tmp}/bus.log") if l.startswith("DROPCOUNT")]
check(not drops, "e. candump dropped no frames" + (f": {drops[-1]}" if drops else ""))
print(f"RESULT {res['pass']} {res['fail']}")
EOF
sed '/^RESULT /d' "$tmp/checks.out"
read -r _ p f < <(grep '^RESULT ' "$tmp/checks.out") || { p=0; f=1; echo "  FAIL: the analysis did not finish"; }
passed=$((passed + p))
failed=$((failed + f))

[ "$rc_b" -eq 137 ] && pass "channel B died of kill -9 (status 137)" || fail "channel B exit status $rc_b, not 137"
[ "$rc_a" -eq 0 ] && pass "channel A exited 0 on SIGTERM" || { fail "channel A exit status $rc_a on SIGTERM"; tailof "$tmp/a.err"; }
if [ "$kind_a" = linux ]; then
  # Its exit records: the system calls per cycle it counted itself.
  if grep -q '"event":"health","check":"syscalls_per_cycle","value":[0-9.]*,"bound":null,"detail":"median","number":[1-9]' "$tmp/a.jsonl"; then
    pass "channel A logged its system calls per cycle at exit ($(grep -o '"syscalls_per_cycle","value":[0-9.]*,"bound":null,"detail":"median"' "$tmp/a.jsonl" | grep -o 'value":[0-9.]*' | cut -d: -f2) median)"
  else
    fail "channel A's event log has no syscalls_per_cycle median record at exit"
  fi
fi
for ch in a b; do
  echo "  channel $ch events: $(wc -l <"$tmp/$ch.jsonl" 2>/dev/null || echo 0) lines; stderr: $(wc -l <"$tmp/$ch.err") lines"
done
if [ -n "${E2E_LOG:-}" ]; then
  if grep '^(' "$tmp/bus.log" >"$E2E_LOG"; then pass "bus log kept at $E2E_LOG"; else fail "cannot write $E2E_LOG"; fi
fi
finish
