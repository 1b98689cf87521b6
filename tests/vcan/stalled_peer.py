#!/usr/bin/env python3
"""stalled_peer.py: stops one PLC channel process across its peer deadline.

Plays, for one channel process under test (the "channel"), everything else
of the cell: the six drives and the handle on the field bus (frames from
tests/thirdparty/icd_producer.py, which follows can_protocol/ICD.md) and the
other channel on the link, whose verdict for each cycle is the channel's
own verdict for it under the other COB-ID (a peer that always agrees: the
channels' computations are not the subject here, the front end's is).

Motion: none (all joints at 0, the shipped cell's safe home). Handle:
enabling device in the middle throughout, e-stop healthy, reset pressed for
cycles RESET..RESET+4, so that the channel reaches the run state.

The stall, at each cycle k of --stall-every after --warm-up: once the
channel's verdict for k is on the link (its vote for k now waits for the
peer), the channel gets SIGSTOP; once it is stopped, the peer's verdict for k
is sent (well before the channel's peer deadline, 3T/4 after its verdict);
cycle k + 1's frames are sent at their usual time, or 1 ms after that
deadline if the cycle ran late, and only then SIGCONT. The channel wakes with both buses' frames queued, its peer
deadline for k passed: the verdict came in time and must count. Read after
the field's frames, cycle k + 1's decision would find k overdue and vote it
without the peer: peer_verdict_missing, a trip.

A stall counts as exercised only when its timing is as described (a guest
stall of its own can spoil one): the peer runs at SCHED_FIFO (--rt-priority)
on the channel's one CPU, so that the stop lands right after the channel's
verdict, inside its read of the queues; the channel stopped and the peer's
verdict sent less than 3T/4 after cycle k's frames were sent, and cycle
k + 1's sent more than 3T/4 after the channel's verdict for k was received.

Output, one "tag key=value ..." line each: "state" when the channel's
verdicts first show the run state, "stall" per stall (k, exercised, the
times in ms from cycle k's frames), "end". Exit status 0 when the cycles
ran (the verdicts were judged by the caller from the event log and the STO
frames logged with --sto-log), 2 for a bad command line or a channel that
does not answer.
"""

import argparse
import os
import select
import signal
import socket
import struct
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "thirdparty"))
import icd_producer as icd  # noqa: E402  (the ICD's frames, written from the ICD alone)

LINK_COB = {"a": 0x181, "b": 0x182}
OTHER = {"a": "b", "b": "a"}
RESET_CYCLE = 5


def link_socket(iface, listen_cob):
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    mask = socket.CAN_EFF_FLAG | socket.CAN_RTR_FLAG | socket.CAN_SFF_MASK
    s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, struct.pack("=II", listen_cob, mask))
    s.bind((iface,))
    s.setblocking(False)
    return s


def mirrored(verdict, cob):
    """The channel's verdict frame data under the other channel's COB-ID."""
    body = bytes(verdict[:7])
    return body + bytes([icd.crc8_autosar(bytes([cob & 0xFF, cob >> 8]) + body)])


def stopped(pid):
    with open(f"/proc/{pid}/stat") as f:
        return f.read().rsplit(")", 1)[1].split()[0] in ("T", "t")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pid", type=int, required=True, help="the channel process")
    ap.add_argument("--channel", choices=("a", "b"), required=True, help="which channel it is")
    ap.add_argument("--period-ms", type=float, required=True)
    ap.add_argument("--srvt-ms", type=float, required=True, help="the cell's cycle.srvt_ms")
    ap.add_argument("--field", default="vcan0")
    ap.add_argument("--link", default="vcan1")
    ap.add_argument("--warm-up", type=int, default=40, help="cycles before the first stall")
    ap.add_argument("--stalls", type=int, default=6)
    ap.add_argument("--stall-every", type=int, default=12, help="cycles from one stall to the next")
    ap.add_argument("--sto-log", required=True, help="the channel's STO halves: <cycle> <data hex>")
    ap.add_argument("--rt-priority", type=int, help="SCHED_FIFO priority, above the channel's")
    args = ap.parse_args()

    T = args.period_ms / 1000.0
    deadline_s = 0.75 * T
    own_cob = LINK_COB[args.channel]
    peer_cob = LINK_COB[OTHER[args.channel]]
    sto_cob = icd.STO_NORMAL if args.channel == "a" else icd.STO_INVERTED
    field = icd.Bus(args.field)
    link = link_socket(args.link, own_cob)
    # Stalls alternate: a verdict stall, then a half stall.
    stall_at = {args.warm_up + i * args.stall_every: ("verdict" if i % 2 == 0 else "half")
                for i in range(args.stalls)}
    srvt_s = args.srvt_ms / 1000.0
    total = args.warm_up + args.stalls * args.stall_every + 10
    sto_log = open(args.sto_log, "w")
    cycle_of_counter = {}

    def out(tag, **kv):
        print(tag, " ".join(f"{k}={v}" for k, v in kv.items()), flush=True)

    # The stop must land right after the channel's verdict, inside its read
    # of the queues: the peer, woken by that verdict, preempts the channel at
    # once only from a real-time priority above it, on the channel's CPU.
    # Without one the stop lands in the channel's wait, and no stall counts.
    rt_ok = False
    if args.rt_priority is not None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.rt_priority))
            rt_ok = True
        except (OSError, AttributeError) as e:
            print(f"stalled_peer: no SCHED_FIFO {args.rt_priority}: {e}", file=sys.stderr)
    cpus = os.sched_getaffinity(0)
    if len(cpus) != 1 or cpus != os.sched_getaffinity(args.pid):
        rt_ok = False
        print("stalled_peer: the peer and the channel do not share one CPU", file=sys.stderr)
    out("setup", rt=int(rt_ok))

    def drain_field():
        while (f := field.receive()) is not None:
            _, can_id, data = f
            if can_id == sto_cob and len(data) == 4:
                raw = data if can_id == icd.STO_NORMAL else bytes(~b & 0xFF for b in data)
                sto_log.write(f"{cycle_of_counter.get(raw[2], -1)} {raw.hex().upper()}\n")

    def verdict_for(counter, until):
        """The channel's verdict for counter, as (receive time, data), or None by until."""
        while True:
            drain_field()
            while True:
                try:
                    raw = link.recv(16)
                except BlockingIOError:
                    break
                can_id, dlc, data = icd.CAN_FRAME.unpack(raw)
                if (can_id & socket.CAN_SFF_MASK) == own_cob and dlc == 8 and data[0] == counter:
                    return time.monotonic(), data
            now = time.monotonic()
            if now >= until:
                return None
            select.select([link, field.sock], [], [], until - now)

    run_seen = False
    resume_after_send = False
    misses = 0
    start = time.monotonic()
    for cycle in range(total):
        t_cycle = start + cycle * T
        if resume_after_send:  # k + 1 after k's peer deadline, though the cycle ran late
            t_cycle = max(t_cycle, stall["t_verdict"] + deadline_s + 0.001)
        while (now := time.monotonic()) < t_cycle:
            drain_field()
            select.select([field.sock], [], [], t_cycle - now)
        counter = cycle & 0xFF
        frames = []
        for axis in range(1, 7):
            n, i = icd.encoder_payload(axis, 0, 0, counter)
            frames += [(icd.ENC_COB[axis - 1], n), (icd.ENC_COB[axis - 1] + 1, i)]
        reset = RESET_CYCLE <= cycle < RESET_CYCLE + 5
        n, i = icd.handle_payload(0x01, True, reset, counter)
        half_stall = run_seen and stall_at.get(cycle) == "half"
        # A half stall's handle pair: its inverted half only while the channel is stopped.
        frames += [(icd.HANDLE_COB, n)] if half_stall else [(icd.HANDLE_COB, n), (icd.HANDLE_COB + 1, i)]
        held_half = i
        cycle_of_counter[counter] = cycle
        field.send_all(frames)
        t_sent = time.monotonic()
        if t_sent - t_cycle > T / 2:  # the peer itself was held up: a stall of the guest
            out("late", cycle=cycle, ms=f"{(t_sent - t_cycle) * 1000.0:.1f}")
        if resume_after_send:
            os.kill(args.pid, signal.SIGCONT)
            resume_after_send = False
            next_ms = (t_sent - stall["t_verdict"]) * 1000.0
            exercised = stall["exercised"] and next_ms > deadline_s * 1000.0
            out("stall", k=stall["k"], kind="verdict", exercised=int(exercised),
                verdict_ms=f"{stall['verdict_ms']:.2f}",
                stopped_ms=f"{stall['stopped_ms']:.2f}", peer_sent_ms=f"{stall['peer_sent_ms']:.2f}",
                next_after_verdict_ms=f"{next_ms:.2f}")
        got = verdict_for(counter, t_sent + deadline_s)
        if got is None:
            misses += 1
            if misses > 3:
                print(f"stalled_peer: no verdict from channel {args.channel} for cycle {cycle}",
                      file=sys.stderr)
                return 2
            continue
        t_verdict, verdict = got
        if not run_seen and verdict[2] & 0x03 == 0:
            run_seen = True
            out("state", name="run", cycle=cycle)
        if half_stall:
            os.kill(args.pid, signal.SIGSTOP)
            for _ in range(2000):
                if stopped(args.pid):
                    break
                time.sleep(0.0002)
            t_stopped = time.monotonic()
            field.send_all([(icd.HANDLE_COB + 1, held_half)])
            t_half = time.monotonic()
            link.send(icd.CAN_FRAME.pack(peer_cob, 8, mirrored(verdict, peer_cob)))
            # Resume once the first half is older than SRVT by the clock, before
            # the peer deadline: only SRVT is judged at the channel's clock read.
            t_resume = t_sent + srvt_s + 0.002
            while (now := time.monotonic()) < t_resume:
                pass
            os.kill(args.pid, signal.SIGCONT)
            exercised = (rt_ok and t_half - t_sent < srvt_s and
                         t_resume - t_verdict < deadline_s and time.monotonic() - t_sent > srvt_s)
            out("stall", k=cycle, kind="half", exercised=int(exercised),
                verdict_ms=f"{(t_verdict - t_sent) * 1000.0:.2f}",
                stopped_ms=f"{(t_stopped - t_sent) * 1000.0:.2f}",
                half_sent_ms=f"{(t_half - t_sent) * 1000.0:.2f}",
                resumed_ms=f"{(now - t_sent) * 1000.0:.2f}")
        elif cycle in stall_at and run_seen:
            os.kill(args.pid, signal.SIGSTOP)
            for _ in range(2000):  # the channel stops once it runs again
                if stopped(args.pid):
                    break
                time.sleep(0.0002)
            t_stopped = time.monotonic()
            link.send(icd.CAN_FRAME.pack(peer_cob, 8, mirrored(verdict, peer_cob)))
            t_peer = time.monotonic()
            stall = {"k": cycle, "t_verdict": t_verdict,
                     "verdict_ms": (t_verdict - t_sent) * 1000.0,
                     "stopped_ms": (t_stopped - t_sent) * 1000.0,
                     "peer_sent_ms": (t_peer - t_sent) * 1000.0,
                     "exercised": rt_ok and stopped(args.pid) and t_peer - t_sent < deadline_s}
            resume_after_send = True
        else:
            link.send(icd.CAN_FRAME.pack(peer_cob, 8, mirrored(verdict, peer_cob)))
    if resume_after_send:
        os.kill(args.pid, signal.SIGCONT)
    end = time.monotonic() + 2 * T
    while time.monotonic() < end:
        drain_field()
        select.select([field.sock], [], [], 0.002)
    sto_log.close()
    out("end", cycles=total, wall_s=f"{time.monotonic() - start:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
