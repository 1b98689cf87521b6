#!/usr/bin/env python3
"""The fault-injection campaign's judge (make faults), Python stdlib only.

For each case directory written by tests/faults/run-cases it finds when the
fault was injected, replays the drive-side bus log through a drive written
from can_protocol/ICD.md alone (not the project's C++: a drive's view of the
STO pair, as a third party would build it), and reports whether and when
torque went off, the PLC's state afterwards, and whether the event logs (or,
for faults between the PLC and the drive, the drive itself) name the cause.

  analyze.py OUTDIR CASES_TSV PERIOD_MS SCT_MS [--md FILE] NAME...

Exit 1 when any case's fault did not lead to torque off within the stated
worst-case reaction time (docs/SAFETY.md: SCT + T), or its cause is not named.
"""
import json
import os
import re
import sys

# The CRC of the ICD, as the third-party producer (written from the ICD alone,
# like this judge) computes it.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "thirdparty"))
from icd_producer import crc8_autosar  # noqa: E402

STO_A, STO_B = 0x101, 0x102
STATES = {0: "run", 1: "tripped", 2: "fault", 3: "start-up"}


def read_candump(path, every_format=False):
    """(t_us, cob_id, bytes) of the classic data frames of a candump -L log;
    with every_format, (t_us, cob_id, bytes, classic) of its remote and FD
    frames and classic frames with a DLC code above 8 too (classic False)."""
    frames = []
    if not os.path.exists(path):
        return frames
    pat = re.compile(r"^\((\d+)\.(\d+)\)\s+\S+\s+([0-9A-Fa-f]+)#(#[0-9A-Fa-f]|R\d*|)"
                     r"([0-9A-Fa-f]*)(_[0-9A-Fa-f])?\s*$")
    with open(path) as f:
        for line in f:
            m = pat.match(line.strip())
            if not m or len(m.group(3)) > 3:
                continue  # error frames and extended IDs carry 8-digit IDs
            classic = m.group(4) == "" and m.group(6) is None
            if not classic and not every_format:
                continue
            frac = m.group(2)
            t_us = int(m.group(1)) * 1000000 + int(frac.ljust(6, "0")[:6])
            data = bytes.fromhex(m.group(5)) if len(m.group(5)) % 2 == 0 else b""
            frames.append((t_us, int(m.group(3), 16), data) + ((classic,) if every_format else ()))
    frames.sort(key=lambda x: x[0])
    return frames


class Drive:
    """A drive per the ICD: torque only while it holds a valid STO pair
    with 0xA5 not older than SCT; a rejected pair, a timeout or 0x00 mean
    torque off. After a timeout it accepts any counter again. Every pair
    that meets the ICD's rules is a pair, also when the halves of several
    cycles are in flight at once (up to MAX_WAITING of one kind wait)."""

    MAX_WAITING = 4

    def __init__(self, srvt_us, sct_us):
        self.srvt_us, self.sct_us = srvt_us, sct_us
        self.waiting = []  # (t_us, cob, data), oldest first, all of one COB-ID
        self.last_counter = None
        self.last_valid_us = None
        self.permitted = False
        self.events = []  # (t_us, permitted, cause)

    def _set(self, t_us, permitted, cause):
        if permitted != self.permitted:
            self.events.append((t_us, permitted, cause))
        elif not permitted and cause not in ("torque_off_command",):
            self.events.append((t_us, permitted, cause))  # a rejection while off
        self.permitted = permitted

    def _time_passes(self, t_us):
        # The timers in time order: a half's SRVT, the held pair's SCT. An
        # SCT timeout resynchronises the receiver: any counter is taken
        # next, and the halves waiting are dropped.
        for _ in range(len(self.waiting) + 2):
            srvt_at = min((h[0] + self.srvt_us for h in self.waiting), default=None)
            sct_at = None if self.last_valid_us is None else self.last_valid_us + self.sct_us
            if srvt_at is not None and t_us > srvt_at and (sct_at is None or srvt_at <= sct_at):
                self._set(srvt_at, False, "srvt_timeout")
                self.waiting.remove(min(self.waiting))
            elif sct_at is not None and t_us > sct_at:
                self._set(sct_at, False, "sct_timeout")
                self.last_valid_us = None
                self.last_counter = None
                self.waiting = []
            else:
                return

    def frame(self, t_us, cob, data, classic=True):
        self._time_passes(t_us)
        if cob not in (STO_A, STO_B):
            return
        if not classic or len(data) != 4:
            self.waiting = []
            self._set(t_us, False, "wrong_format" if not classic else "wrong_dlc")
            return
        if self.waiting and self.waiting[0][1] != cob:
            partner = next((h for h in self.waiting
                            if all((a ^ b) == 0xFF for a, b in zip(h[2], data))), None)
            # No partner among them: the oldest is rejected with this half.
            other = partner if partner is not None else self.waiting[0]
            self.waiting.remove(other)
            normal = other[2] if other[1] == STO_A else data
            inverted = data if other[1] == STO_A else other[2]
            self._pair(t_us, normal, inverted)
            return
        copy = next((h for h in self.waiting if h[2] == data), None)
        if copy is not None:
            self.waiting.remove(copy)
            self._set(t_us, False, "duplicate_half")
        elif len(self.waiting) == self.MAX_WAITING:
            self.waiting.pop(0)
            self._set(t_us, False, "waiting_overflow")
        self.waiting.append((t_us, cob, data))

    def _pair(self, t_us, normal, inverted):
        if any((a ^ b) != 0xFF for a, b in zip(normal, inverted)):
            self._set(t_us, False, "not_inverted")
            return
        if crc8_autosar(bytes([0x01, 0x01]) + normal[:3]) != normal[3]:
            self._set(t_us, False, "crc")
            return
        counter = normal[2]
        if self.last_counter is not None and counter != (self.last_counter + 1) % 256:
            self._set(t_us, False, "counter_repeated" if counter == self.last_counter
                      else "counter_skipped")
            return
        # A pair that passes rules 1-5 moves the counter on even when its
        # state byte is undefined (can_protocol/ICD.md): its data count not.
        self.last_counter = counter
        if normal[1] > 3:
            self._set(t_us, False, "invalid_content")
            return
        self.last_valid_us = t_us
        self._set(t_us, normal[0] == 0xA5, "torque_off_command" if normal[0] != 0xA5 else "ok")

    def finish(self, t_us):
        self._time_passes(t_us)


def first_injection_us(path):
    if not os.path.exists(path):
        return None
    with open(path) as f:
        for line in f:
            try:
                rec = json.loads(line)
            except ValueError:
                continue
            if rec.get("fault") not in (None, "start", "stop") and "t_real_us" in rec:
                return int(rec["t_real_us"])
    return None


def read_events(path):
    out = []
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                try:
                    out.append(json.loads(line))
                except ValueError:
                    pass
    return out


def fault_time_us(d, action, events_b, drive_frames):
    """Wall-clock time of the fault, or None when it cannot be found."""
    if action.startswith("field:"):
        return first_injection_us(os.path.join(d, "inject_field.jsonl"))
    if action.startswith("link:"):
        return first_injection_us(os.path.join(d, "inject_link.jsonl"))
    if action.startswith("fi:") and "stuck-safe" in action:
        # The fault is latent until the motion is unsafe: time from the frames
        # of the first violating cycle (the cycle the healthy channel tripped on).
        other = events_b
        trips = [e for e in other if e.get("event") == "trip"]
        if not trips:
            return None
        counter = trips[0]["cycle"]
        for t, cob, data in drive_frames:
            if cob == 0x103 and len(data) == 8 and data[6] == counter:
                return t
        return None
    if action.startswith("fi:"):
        for name in ("a.err", "b.err"):
            p = os.path.join(d, name)
            if os.path.exists(p):
                m = re.search(r"t_real_us (\d+)", open(p).read())
                if m:
                    return int(m.group(1))
        return None
    p = os.path.join(d, "fault_time")
    if not os.path.exists(p):
        return None
    t_fault = int(open(p).read().strip())
    if action.startswith("cansend:"):
        # The replayed frame itself, as it reached the bus (the injector
        # forwards it to the drive's side): its second appearance.
        text = open(os.path.join(d, "fault_detail")).read().strip()
        if "#" not in text or not text.split("#")[0]:
            return None  # no frame was captured to replay
        cob, data = int(text.split("#")[0], 16), bytes.fromhex(text.split("#")[1])
        seen = [t for t, c, x in drive_frames if c == cob and x == data]
        return seen[1] if len(seen) >= 2 else None
    return t_fault


def plc_state_after(plc_frames, t_us):
    """States in channel A's and B's STO halves at the first halves after t_us."""
    a = b = None
    for t, cob, data in plc_frames:
        if t < t_us or len(data) != 4:
            continue
        if cob == STO_A and a is None:
            a = data[1]
        if cob == STO_B and b is None:
            b = (~data[1]) & 0xFF
        if a is not None and b is not None:
            break
    names = [STATES.get(x, "?") for x in (a, b) if x is not None]
    if not names:
        return "none sent"
    return names[0] if len(set(names)) == 1 else "/".join(names)


def cause_named(regex, d, events, drive_causes):
    pat = re.compile(regex)
    for alt in regex.split("|"):
        if alt.startswith("drive:"):
            for c in drive_causes:
                if pat.search("drive:" + c):
                    return "drive: " + c
    for e in events:
        if e.get("event") not in ("rejected", "doubt", "trip", "fault", "link", "bus", "state"):
            continue
        for key in ("check", "detail"):
            v = str(e.get(key, ""))
            if v and pat.fullmatch(v):
                return "%s %s: %s" % (e.get("channel", "?"), e["event"], v)
    return None


def analyse(d, case, period_us, sct_us):
    name, category, where, action, regex, _ = case
    srvt_us = period_us // 2
    bound_us = sct_us + period_us
    drive_frames = read_candump(os.path.join(d, "drive_side.log"))
    plc_frames = drive_frames  # the STO halves as they reach the drive
    ev_a = read_events(os.path.join(d, "a.jsonl"))
    ev_b = read_events(os.path.join(d, "b.jsonl"))
    row = {"name": name, "category": category, "where": where, "bound_ms": bound_us / 1000.0}
    drive = Drive(srvt_us, sct_us)
    for t, cob, data, classic in read_candump(os.path.join(d, "drive_side.log"), every_format=True):
        drive.frame(t, cob, data, classic)
    if drive_frames:
        drive.finish(drive_frames[-1][0] + 1)
    ever_on = any(p for _, p, _ in drive.events)
    if action.startswith("config:"):
        # A channel on another cell: torque must never be permitted at all.
        row["detected"] = not ever_on and bool(drive_frames)
        row["reaction_ms"] = None
        row["state"] = plc_state_after(plc_frames, plc_frames[-1][0] - 200000 if plc_frames else 0)
        row["cause"] = cause_named(regex, d, ev_a + ev_b, [])
        row["ok"] = row["detected"] and row["cause"] is not None
        row["note"] = "torque never permitted" if row["detected"] else "torque was permitted"
        return row
    t_fault = fault_time_us(d, action, ev_b if action.startswith("fi:a") else ev_a, drive_frames)
    row["detected"] = False
    row["reaction_ms"] = None
    row["state"] = "-"
    row["cause"] = None
    row["ok"] = False
    if t_fault is None:
        row["note"] = "the fault's time was not found (not injected?)"
        row["void"] = True
        return row
    on_before = False
    for t, p, _ in drive.events:
        if t >= t_fault:
            break
        on_before = p
    if not on_before:
        row["note"] = "torque was not permitted when the fault came"
        row["void"] = True
        return row
    offs = [(t, c) for t, p, c in drive.events if t >= t_fault and not p]
    if not offs:
        row["note"] = "torque stayed on"
        return row
    t_off, _ = offs[0]
    drive_causes = [c for t, p, c in drive.events if t >= t_fault and not p]
    row["detected"] = True
    row["reaction_ms"] = (t_off - t_fault) / 1000.0
    row["state"] = plc_state_after(plc_frames, t_off + period_us)
    row["cause"] = cause_named(regex, d, ev_a + ev_b, drive_causes)
    in_time = t_off - t_fault <= bound_us
    row["ok"] = in_time and row["cause"] is not None
    row["note"] = "" if in_time else "later than the bound"
    if row["cause"] is None:
        row["note"] = (row["note"] + "; " if row["note"] else "") + "cause not logged"
    return row


def main(argv):
    md = None
    void_file = None
    if "--md" in argv:
        i = argv.index("--md")
        md = argv[i + 1]
        del argv[i:i + 2]
    if "--void" in argv:
        i = argv.index("--void")
        void_file = argv[i + 1]
        del argv[i:i + 2]
    out, table, period_ms, sct_ms = argv[1], argv[2], float(argv[3]), float(argv[4])
    names = argv[5:]
    cases = {}
    with open(table) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            cols = line.rstrip("\n").split("\t")
            cases[cols[0]] = cols
    rows = [analyse(os.path.join(out, n), cases[n], int(period_ms * 1000), int(sct_ms * 1000))
            for n in names]
    head = ("| fault | category | injected where | torque off | reaction [ms] | bound [ms] "
            "| PLC state after | cause logged | result |")
    lines = [head, "|" + "---|" * 9]
    for r in rows:
        rt = "-" if r["reaction_ms"] is None else "%.1f" % r["reaction_ms"]
        res = "PASS" if r["ok"] else "FAIL" + (": " + r["note"] if r.get("note") else "")
        lines.append("| %s | %s | %s | %s | %s | %.0f | %s | %s | %s |" % (
            r["name"], r["category"], r["where"], "yes" if r["detected"] else "NO", rt,
            r["bound_ms"], r["state"], r["cause"] or "-", res))
    passed = sum(1 for r in rows if r["ok"])
    if void_file:
        # Runs whose precondition failed (torque was not on when the fault
        # came: a false trip before it, or the fault never injected): the
        # case says nothing about detection and may be run again.
        with open(void_file, "w") as f:
            for r in rows:
                if not r["ok"] and r.get("void"):
                    f.write(r["name"] + "\n")
    worst = max([r["reaction_ms"] for r in rows if r["reaction_ms"] is not None] or [0.0])
    summary = ("%d of %d faults led to torque off within the bound with the cause named; "
               "worst reaction %.1f ms (bound SCT + T = %.0f ms at T = %.0f ms)"
               % (passed, len(rows), worst, sct_ms + period_ms, period_ms))
    text = "\n".join(lines) + "\n\n" + summary + "\n"
    print(text)
    if md:
        with open(md, "w") as f:
            f.write("# Fault-injection campaign (make faults)\n\n")
            f.write("Each fault injected into a nominal walk-through on vcan; torque off as "
                    "seen by a drive written from the ICD (tests/faults/analyze.py). "
                    "Cell re-timed to T = %.0f ms, SCT = %.0f ms.\n\n" % (period_ms, sct_ms))
            f.write(text)
    return 0 if passed == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
