#!/usr/bin/env bash
# The replay makes the live decisions: the bus log that tests/vcan/e2e_plc.sh
# recorded on vcan (both PLC processes live) is fed to plc-replay, and every
# STO half the replay computes must equal the one recorded on the bus for the
# same counter at the same moment (within half a cycle), for every live decision
# made on encoder data while both live channels were sending. Runs inside scripts/with-vcan after
# e2e_plc.sh; the log path comes in E2E_LOG.
#
# Live decisions that cannot be replayed are left out (counted):
#   - a live watchdog decision (the producer stalled): no data to compare on;
#   - only where a channel is a flashed image (E2E_CHANNEL_A or E2E_CHANNEL_B
#     = flashed, as for e2e_plc.sh), a live decision held up past the
#     watchdog. A Linux process judges a deadline before it takes a frame the
#     kernel stamped after it, as the replay does, so for it this is compared
#     as any other. A board's CAN driver stamps a frame when a pass reads it,
#     which says nothing of when it came: where a cycle's data came after the
#     watchdog's deadline, the replay decides that cycle at the deadline as
#     incomplete and trips, while a board that the guest's emulation held up
#     past the same deadline takes the data its pass reads and decides from
#     it. Both are right for what each saw. The
#     judge knows such a cycle by four facts, each checked on the bus log
#     (held_up below): the replay decided it with the inputs bit cleared; its
#     data came after that decision and more than 1.5 T after the cycle
#     before's, and the replay's decision was not before that deadline; and the
#     live channel sent no half for it from that deadline until its half from
#     the data (a live PLC on time sends its own watchdog half, and its later
#     decision of the data is the ICD's counter repeat: compared as any other).
#     From there the replay is tripped and the live PLC is not, so the judge
#     compares again from the replay's next running state (the next reset; to
#     the end if there is none). In between, only torque the replay permits and
#     the live PLC does not still counts as a difference.
# A clean run compares about 445 halves, and must compare at least 200. A run
# with one held-up stretch must compare at least 150: wherever the stretch
# falls, run 1 up to its reset and run 2 from its reset give about 170 (at the
# shipped 20 ms test cell). A run with two such stretches fails (make test
# runs the sequence once more).
set -uo pipefail
build=${1:-build}
log=${E2E_LOG:-}
config=${E2E_CONFIG:-config/ga_ol.toml}
if [ -z "$log" ] || [ ! -s "$log" ]; then
  echo "replay_matches_live.sh: no recorded log (E2E_LOG='$log'): run e2e_plc.sh first"
  echo "replay_matches_live.sh: 0 passed, 1 failed"
  exit 1
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if ! "$build/bin/plc-replay" --config "$config" "$log" >"$tmp/replay.csv" 2>"$tmp/err"; then
  cat "$tmp/err"
  echo "replay_matches_live.sh: 0 passed, 1 failed"
  exit 1
fi
period_s=$(awk -F'[ =]+' '/^period_ms/ {print $2 / 1000; exit}' "$config")
flashed=0
[ "${E2E_CHANNEL_A:-linux}" = flashed ] || [ "${E2E_CHANNEL_B:-linux}" = flashed ] && flashed=1
python3 - "$log" "$tmp/replay.csv" "$period_s" "$flashed" <<'PY'
import sys
log, csv, period = sys.argv[1], sys.argv[2], float(sys.argv[3])
flashed = sys.argv[4] == "1"       # a board may be held up past the watchdog
slack = period / 2
live = {"a": [], "b": []}          # (time_s, counter, command)
encoder = []                       # (time_s, counter) of axis 1's normal frames
first_encoder = None
for line in open(log):
    if not line.startswith("("):
        continue
    ts, iface, frame = line.split()[:3]
    if iface != "vcan0" or "#" not in frame:
        continue
    t = float(ts.strip("()"))
    cob, data = frame.split("#", 1)
    cob = int(cob, 16)
    b = bytes.fromhex(data) if data and data[0] != "R" else b""
    if cob == 0x103 and len(b) == 8:
        encoder.append((t, b[6]))
        if first_encoder is None:
            first_encoder = t
    if cob == 0x101 and len(b) == 4:
        live["a"].append((t, b[2], b[0]))
    elif cob == 0x102 and len(b) == 4:
        live["b"].append((t, (~b[2]) & 0xFF, (~b[0]) & 0xFF))
rows = []                          # (time_s, counter, a_sto, b_sto, a_bits, b_bits, state)
for n, line in enumerate(open(csv)):
    if n == 0:
        continue
    f = line.strip().split(",")
    rows.append((float(f[1]), int(f[0]), f[4], f[5], f[2], f[3], f[6]))
end = min(live["a"][-1][0] if live["a"] else 0, live["b"][-1][0] if live["b"] else 0) - 2 * period
start = (first_encoder or 0) + 3 * period
# Only the live decisions made on data count: an STO half for counter k that
# left within half a cycle after axis 1's frame of cycle k. A live watchdog
# decision (the guest stalled, the data came late) has no data to compare on.
import bisect
enc_by_counter = {}
for t, c in encoder:
    enc_by_counter.setdefault(c, []).append(t)
def data_decision(t, counter):
    return any(0 <= t - te <= slack for te in enc_by_counter.get(counter, []))
rows.sort()
row_times = [r[0] for r in rows]
INPUTS = 5                         # the inputs bit's column in the replay's bits
# Stretches where the replay, never held up, decided a cycle by its watchdog
# that the live PLC, held up past the same deadline, decided from the data
# that had come by then (see the file comment): (from_s, until_s, counter).
held = []
WATCHDOG = 1.5 * period            # the engine's: 1.5 T after the last decision
EARLY = 0.0005                     # a decision's time is its completing frame's, not axis 1's
def data_before(counter, before):
    ts = [te for te in enc_by_counter.get(counter, []) if te < before]
    return max(ts) if ts else None
def held_up(side, t, counter):
    """The time of the replay's watchdog decision of `counter` that the live
    half at t (a decision from data) was held up past, or None. Each fact is
    taken from the bus log, not from the replay alone:
      1. the replay decided `counter` with its inputs bit cleared, at r0 <= t;
      2. the data of `counter` came after r0, within half a cycle;
      3. it came more than 1.5 T after the data of the cycle before, and r0
         is not before that deadline (the replay's watchdog was not early);
      4. this live channel sent no half for `counter` from just before r0
         until t: a live PLC on time sends its own watchdog half then, and
         deciding the late data again later is the ICD's counter repeat."""
    bits = 4 if side == "a" else 5
    for r in rows[bisect.bisect_left(row_times, t - slack):]:
        if r[0] > t:
            break
        if r[1] != counter or r[bits][INPUTS] != "0":
            continue
        data = [te for te in enc_by_counter.get(counter, []) if 0 < te - r[0] <= slack]
        prev = data_before((counter - 1) & 0xFF, r[0])
        if not data or prev is None:
            return None
        if data[0] - prev <= WATCHDOG or r[0] < prev + WATCHDOG - EARLY:
            return None
        if any(c == counter and r[0] - 2 * EARLY <= tl < t for tl, c, _ in live[side]):
            return None
        return r[0]
    return None
def replay_runs_again(after_s):
    for r in rows[bisect.bisect_right(row_times, after_s):]:
        if r[6] == "0":
            return r[0]
    return float("inf")
def in_held(t):
    return any(lo <= t < hi for lo, hi, _ in held)
def in_window(t):
    return start <= t <= end
# First every held-up stretch, from either channel's halves: the replay's
# voter trips both of its channels there.
for side in ("a", "b"):
    for t, counter, cmd in live[side]:
        if flashed and in_window(t) and data_decision(t, counter) and not in_held(t):
            t_watchdog = held_up(side, t, counter)
            if t_watchdog is not None:
                held.append((t_watchdog, replay_runs_again(t_watchdog), counter))
compared = mismatched = skipped = left_held = 0
for side, col in (("a", 2), ("b", 3)):
    for t, counter, cmd in live[side]:
        if not in_window(t):
            continue
        if not data_decision(t, counter):
            skipped += 1
            continue
        i = bisect.bisect_left(row_times, t - slack)
        # This channel's vote of the counter: where one channel voted twice
        # before the other, plc-replay prints each vote in a row of its own.
        match = [r for r in rows[i:i + 12]
                 if r[1] == counter and abs(r[0] - t) <= slack and r[col] != "--"]
        if in_held(t):
            # The replay is tripped here and the live PLC need not be: only
            # torque the replay permits and the live PLC does not can differ.
            if match and match[0][col] == "A5" and cmd != 0xA5:
                mismatched += 1
                print(f"  channel {side} counter {counter} at {t:.6f}: live 00, replay A5 (held-up stretch)")
            left_held += 1
            continue
        compared += 1
        want = "A5" if cmd == 0xA5 else "00"
        got = match[0][col] if match else "missing"
        if got != want:
            mismatched += 1
            if mismatched <= 10:
                print(f"  channel {side} counter {counter} at {t:.6f}: live {want}, replay {got}")
print(f"live watchdog decisions left out: {skipped}")
for lo, hi, counter in sorted(set(held)):
    print(f"live PLC held up past the watchdog at counter {counter} ({lo:.6f}): "
          f"compared again from {hi:.6f}, the replay's next running state")
print(f"live decisions held up past the watchdog, and those after them, left out: {left_held}")
print(f"replay against live: {compared} STO halves compared, {mismatched} differ")
stretches = len(set(held))
ok = mismatched == 0 and (compared >= 200 if stretches == 0 else stretches == 1 and compared >= 150)
if stretches > 1:
    print(f"{stretches} held-up stretches: more than one guest stall of this kind in a run fails it")
print(f"replay_matches_live.sh: {1 if ok else 0} passed, {0 if ok else 1} failed")
sys.exit(0 if ok else 1)
PY
