#!/usr/bin/env bash
# A PLC channel process held up inside its read of the queues still counts
# what came in time meanwhile. Run from the repository root, inside the
# guest:
#   scripts/with-vcan bash tests/vcan/stalled_channel.sh BUILD_DIR
#
# For each channel, `BUILD_DIR/bin/plc --channel C --config CONFIG --field
# vcan0 --link vcan1` runs alone against tests/vcan/stalled_peer.py, which
# plays the drives, the handle and the other channel (it returns each verdict
# under the other COB-ID), brings the channel to the run state and then
# stops it (SIGSTOP) six times, each right after its verdict for a cycle k
# left, alternately:
#   - across the peer deadline: the peer's verdict for k, then cycle k + 1's
#     frames are queued, and the deadline (3T/4 after the verdict) passes;
#   - across SRVT: cycle k's handle pair came with its normal half only; its
#     inverted half comes within SRVT, and the stop lasts until the normal
#     half is older than SRVT (before the peer deadline).
# Checks, per channel:
#   a. the channel reaches the run state, and at least 2 stalls of each kind
#      are exercised (stalled_peer.py says which; a stall of the guest itself
#      can spoil the timing of one, and none counts unless the peer runs at
#      SCHED_FIFO on the channel's one CPU: only so does the stop land
#      inside the channel's read of its queues);
#   b. no peer_verdict_missing for the cycle of a stall across the deadline;
#   c. no srvt_timeout in the run;
#   d. its STO half for every exercised stall's cycle left once, permitting
#      torque, and the channel neither tripped nor faulted from the run state
#      to the peer's last cycle.
# A run in which the peer itself sent a cycle more than T/2 late (the guest
# stalled, which the channel's watchdog rightly answers with a trip) and a
# check failed is void, said so, and run again: three runs per channel at most.
# b and d fail (checked) when the process neither takes its queues once more
# before judging what is due at its clock read nor looks at the link before
# a vote without the peer's verdict; c and d fail (checked) without that
# second read alone.
#
# Ends with "stalled_channel.sh: N passed, M failed"; exit status 0 only if
# M = 0. Environment: E2E_CONFIG=FILE, the cell (default the 20 ms cell
# tests/configs/good/ga_ol_20ms.toml: stopping a process takes the
# user-mode-linux guest 2-3 ms, most of the 4 ms cell's 3 ms deadline);
# E2E_KEEP=1 keeps the work directory and prints its path;
# E2E_PYTHON=INTERPRETER.
set -uo pipefail

build=${1:?usage: scripts/with-vcan bash tests/vcan/stalled_channel.sh BUILD_DIR}
plc=$build/bin/plc
peer=tests/vcan/stalled_peer.py
config=${E2E_CONFIG:-tests/configs/good/ga_ol_20ms.toml}
cycle_value() {  # cycle_value KEY: an integer of the cell's [cycle] table
  sed -n '/^\[cycle\]/,/^\[/{s/^'"$1"' *= *\([0-9]*\).*/\1/p}' "$config" 2>/dev/null | head -n 1
}
period_ms=$(cycle_value period_ms)
srvt_ms=$(cycle_value srvt_ms)
py=${E2E_PYTHON:-}
if [ -z "$py" ]; then
  if [ -x /usr/bin/python3 ]; then py=/usr/bin/python3; else py=python3; fi
fi

if [ ! -f "$peer" ] || [ ! -f "$config" ] || [ -z "$period_ms" ] || [ -z "$srvt_ms" ]; then
  echo "stalled_channel.sh: run from the repository root (and a cell with cycle.period_ms and srvt_ms)" >&2
  exit 2
fi
# shellcheck source=tests/cli/lib.bash
source tests/cli/lib.bash
for n in vcan0 vcan1; do
  if ! ip link show dev "$n" 2>/dev/null | grep -q 'UP'; then
    echo "stalled_channel.sh: $n is not up; run it as: scripts/with-vcan bash $0 $build" >&2
    exit 2
  fi
done
if [ ! -x "$plc" ]; then
  fail "$plc not built"
  summary stalled_channel.sh
  exit
fi
rt=()
if chrt -f 90 true 2>/dev/null; then rt=(--rt-priority 90); fi
# One CPU for the channel and the peer (the user-mode-linux guest has only
# one; QEMU's has two), so that the peer preempts the channel at its verdict.
pin=()
if taskset -c 0 true 2>/dev/null; then pin=(taskset -c 0); fi

tmp=$(mktemp -d)
pid=
cleanup() {
  [ -n "$pid" ] && kill -CONT "$pid" 2>/dev/null && kill "$pid" 2>/dev/null
  if [ "${E2E_KEEP:-}" = 1 ]; then echo "stalled_channel.sh: logs kept in $tmp" >&2; else rm -rf "$tmp"; fi
}
trap cleanup EXIT

echo "config $config: period $period_ms ms; peer at ${rt[*]:-no real-time priority}"
max_attempts=3
for ch in a b; do
  for attempt in $(seq "$max_attempts"); do
    if [ "$attempt" -eq 1 ]; then echo "channel $ch:"; else echo "channel $ch, run $attempt:"; fi
    "${pin[@]}" "$plc" --channel "$ch" --config "$config" --field vcan0 --link vcan1 \
      --events "$tmp/$ch.jsonl" >"$tmp/$ch.out" 2>"$tmp/$ch.err" &
    pid=$!
    if ! scripts/wait-started 20 "$tmp/$ch.jsonl"; then
      fail "channel $ch did not start" "$tmp/$ch.err"
      kill "$pid" 2>/dev/null
      pid=
      continue 2
    fi
    "${pin[@]}" "$py" "$peer" "${rt[@]}" --pid "$pid" --channel "$ch" --period-ms "$period_ms" --srvt-ms "$srvt_ms" \
      --sto-log "$tmp/$ch.sto" >"$tmp/$ch.peer" 2>"$tmp/$ch.peer.err"
    rc=$?
    kill -CONT "$pid" 2>/dev/null
    kill -TERM "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
    pid=
    sed 's/^/    /' "$tmp/$ch.peer"
    if [ "$rc" -ne 0 ]; then
      fail "channel $ch: the peer exited $rc" "$tmp/$ch.peer.err"
      continue 2
    fi
    "$py" - "$tmp" "$ch" <<'EOF' >"$tmp/$ch.checks"
import json
import sys

tmp, ch = sys.argv[1:3]
res = {"pass": 0, "fail": 0}


def check(ok, what):
    res["pass" if ok else "fail"] += 1
    print(("  ok: " if ok else "  FAIL: ") + what)


run_cycle, stalls, cycles, late = None, [], 0, []
for line in open(f"{tmp}/{ch}.peer"):
    tag, *kv = line.split()
    d = dict(x.split("=", 1) for x in kv)
    if tag == "state":
        run_cycle = int(d["cycle"])
    elif tag == "stall":
        stalls.append((int(d["k"]), d["kind"], d["exercised"] == "1"))
    elif tag == "late":
        late.append(int(d["cycle"]))
    elif tag == "end":
        cycles = int(d["cycles"])
events = [json.loads(line) for line in open(f"{tmp}/{ch}.jsonl")]
sto = {}
for line in open(f"{tmp}/{ch}.sto"):
    cyc, data = line.split()
    sto.setdefault(int(cyc), []).append(bytes.fromhex(data))

exercised = [k for k, _, ok in stalls if ok]
by_verdict = [k for k, kind, ok in stalls if ok and kind == "verdict"]
by_half = [k for k, kind, ok in stalls if ok and kind == "half"]
check(run_cycle is not None and len(by_verdict) >= 2 and len(by_half) >= 2,
      f"channel {ch} reached the run state (cycle {run_cycle}); stalls exercised: "
      f"{len(by_verdict)} across the peer deadline, {len(by_half)} across SRVT (of "
      f"{len(stalls)}; at least 2 of each)")
missing = sorted({e["cycle"] for e in events if e["check"] == "peer_verdict_missing"})
check(not any(k in missing for k in by_verdict),
      f"no peer_verdict_missing for the cycles stalled across the peer deadline {by_verdict} "
      f"(for cycles: {missing or 'none'})")
srvt = sorted({e["cycle"] for e in events if e["check"] == "srvt_timeout" and
               run_cycle is not None and run_cycle <= e["cycle"] < cycles})
check(not srvt, f"no srvt_timeout in the run (for cycles: {srvt or 'none'}; stalled across "
      f"SRVT: {by_half})")
halves = {k: sto.get(k, []) for k in exercised}
check(all(len(h) == 1 and h[0][0] == 0xA5 and h[0][1] == 0 for h in halves.values()),
      "one STO half permitting torque in the run state for each stalled cycle: " +
      ", ".join(f"{k}: {' '.join(x.hex().upper() for x in h) or 'none'}" for k, h in halves.items()))
after = [e for e in events if e["event"] in ("trip", "fault") or
         (e["event"] == "state" and e["check"] in ("tripped", "fault"))]
# After the peer's last cycle the channel's watchdog decides without inputs or peer.
after = [e for e in after if run_cycle is not None and run_cycle <= e["cycle"] < cycles]
check(not after, f"no trip or fault from the run state to the peer's last cycle ({len(after)}: " +
      (", ".join(f"{e['event']} {e['check']} at {e['cycle']}" for e in after[:4]) or "none") + ")")
late = [c for c in late if run_cycle is not None and run_cycle <= c < cycles]
# A run in which the peer itself sent a cycle more than T/2 late (the guest
# stalled) says nothing of the channel: it is void, and run again.
print(f"checks {res['pass']} {res['fail']} {1 if res['fail'] and late else 0} "
      f"{' '.join(map(str, late)) or '-'}")
EOF
    grep -v '^checks ' "$tmp/$ch.checks"
    read -r _ p f void late_cycles < <(grep '^checks ' "$tmp/$ch.checks" || echo "checks 0 1 0 -")
    if [ "$void" -eq 1 ] && [ "$attempt" -lt "$max_attempts" ]; then
      echo "  void: the peer itself sent cycle(s) $late_cycles more than T/2 late (a stall of the guest); run again"
      continue
    fi
    passed=$((passed + p))
    failed=$((failed + f))
    [ "$f" -eq 0 ] || failures+=("channel $ch: $f of the checks above")
    break
  done
done
summary stalled_channel.sh
