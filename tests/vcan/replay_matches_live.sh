#!/usr/bin/env bash
# The replay makes the live decisions: the bus log that tests/vcan/e2e_plc.sh
# recorded on vcan (both PLC processes live) is fed to plc-replay, and every
# STO half the replay computes must equal the one recorded on the bus for the
# same counter at the same moment (within half a cycle), for every live decision
# made on encoder data while both live channels were sending. Runs inside scripts/with-vcan after
# e2e_plc.sh; the log path comes in E2E_LOG.
#
# One kind of live decision cannot be replayed, and is left out (counted): a
# live watchdog decision (the producer stalled), which has no data to compare
# on. A live PLC held up past the watchdog decides the late cycle as the
# replay does (the engine judges the deadline before it takes a frame received
# after it): that is compared as any other. A clean run compares about 445
# halves, and must compare at least 200.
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
python3 - "$log" "$tmp/replay.csv" "$period_s" <<'PY'
import sys
log, csv, period = sys.argv[1], sys.argv[2], float(sys.argv[3])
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
def in_window(t):
    return start <= t <= end
compared = mismatched = skipped = 0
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
        compared += 1
        want = "A5" if cmd == 0xA5 else "00"
        got = match[0][col] if match else "missing"
        if got != want:
            mismatched += 1
            if mismatched <= 10:
                print(f"  channel {side} counter {counter} at {t:.6f}: live {want}, replay {got}")
print(f"live watchdog decisions left out: {skipped}")
print(f"replay against live: {compared} STO halves compared, {mismatched} differ")
ok = mismatched == 0 and compared >= 200
print(f"replay_matches_live.sh: {1 if ok else 0} passed, {0 if ok else 1} failed")
sys.exit(0 if ok else 1)
PY
