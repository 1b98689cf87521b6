#!/usr/bin/python3
"""Decode a candump log through a DBC with canmatrix and hold every value
against the project's own codec (`plc-dbc --decode LOG`).

    dbc_compare.py --dbc FILE --log LOG --codec CSV [--all-messages]

For every frame of LOG (read here, not by the project's log reader):
  - the DBC has a message of its identifier and DLC;
  - canmatrix decodes exactly the signals the codec names for that line, each
    with the same raw value and a physical value within half a raw step
    (|factor| / 2) of the codec's, and the same value-table name in both
    halves of a pair;
  - an inverted frame's bytes are the bitwise NOT of its partner's (the other
    half of the same pair in the log: the nearest unpaired one), and each of
    its signals has exactly the partner's physical value.
--all-messages: every message of the DBC must occur in LOG.
Prints "dbc_compare: N frames, N signals, N pairs" and the first differences;
exit 0 when none, 1 when any, 2 for bad usage or an unreadable input.
"""

import argparse
import csv
import logging
import re
import sys
from decimal import Decimal

# canmatrix warns at import about the formats whose optional modules Debian
# does not ship (ldf, xls, xlsx): none is used here.
logging.getLogger("canmatrix").setLevel(logging.ERROR)
import canmatrix  # noqa: E402
import canmatrix.formats  # noqa: E402

LINE = re.compile(r"^\((\d+)\.(\d+)\) (\S+) ([0-9A-Fa-f]{3})#([0-9A-Fa-f]*)(?: [RT])?$")
SHOWN = 20


def read_log(path):
    """[(line number, id, bytes)] of the classic standard data frames; others are refused."""
    frames = []
    with open(path, encoding="ascii") as f:
        for number, text in enumerate(f, start=1):
            text = text.rstrip("\n")
            if not text.startswith("("):
                continue
            m = LINE.match(text)
            if m is None or len(m.group(5)) % 2 != 0:
                raise ValueError(f"{path}:{number}: not a classic standard data frame: {text}")
            frames.append((number, int(m.group(4), 16), bytes.fromhex(m.group(5))))
    return frames


def read_codec(path):
    """{line: {signal: (raw, physical)}} and the refused lines."""
    rows = {}
    refused = []
    with open(path, encoding="ascii", newline="") as f:
        for r in csv.DictReader(f):
            line = int(r["line"])
            if r["signal"] == "refused":
                refused.append(f"line {line} ({r['id']}): the codec refuses it: {r['raw']}")
                continue
            rows.setdefault(line, {})[r["signal"]] = (int(r["raw"]), Decimal(r["physical"]))
    return rows, refused


class Compare:
    def __init__(self, db, codec):
        self.db = db
        self.codec = codec
        self.errors = []
        self.signals = 0
        self.pairs = 0
        self.seen = set()
        self.pending = {}  # normal id -> (inverted?, line, data, decoded) of an unpaired half

    def error(self, text):
        self.errors.append(text)

    def frame(self, line, can_id, data):
        msg = self.db.frame_by_id(canmatrix.ArbitrationId(can_id))
        if msg is None:
            self.error(f"line {line}: 0x{can_id:03X} is no message of the DBC")
            return
        if msg.size != len(data):
            self.error(f"line {line}: {msg.name} has DLC {msg.size} in the DBC, {len(data)} here")
            return
        self.seen.add(msg.name)
        decoded = msg.decode(bytearray(data))
        self.signals_of(line, msg, decoded)
        inverted = msg.name.endswith("_inv")
        partner = self.db.frame_by_name(msg.name[:-4] if inverted else msg.name + "_inv")
        if partner is not None:
            if partner.arbitration_id.id != (can_id - 1 if inverted else can_id + 1):
                self.error(f"line {line}: {msg.name}'s partner {partner.name} is not on the "
                           f"next COB-ID")
            self.pair(line, can_id, msg, data, decoded)

    def signals_of(self, line, msg, decoded):
        mine = self.codec.get(line, {})
        if set(mine) != set(decoded):
            self.error(f"line {line}: {msg.name}: the DBC decodes {sorted(decoded)}, "
                       f"the codec {sorted(mine)}")
        for name, value in decoded.items():
            if name not in mine:
                continue
            self.signals += 1
            raw, phys = mine[name]
            sig = value.signal
            if int(value.raw_value) != raw:
                self.error(f"line {line}: {name}: raw {value.raw_value} by the DBC, {raw} by the codec")
            half_step = abs(Decimal(sig.factor)) / 2
            if abs(Decimal(value.phys_value) - phys) > half_step:
                self.error(f"line {line}: {name}: {value.phys_value} {sig.unit} by the DBC, "
                           f"{phys} by the codec")

    def pair(self, line, can_id, msg, data, decoded):
        inverted = msg.name.endswith("_inv")
        normal_id = can_id - 1 if inverted else can_id
        other = self.pending.get(normal_id)
        if other is not None and other[0] == inverted:
            self.error(f"lines {other[1]}/{line}: the same half of 0x{normal_id:03X} twice, "
                       f"no partner between")
        if other is None or other[0] == inverted:
            self.pending[normal_id] = (inverted, line, data, decoded)
            return
        del self.pending[normal_id]
        self.pairs += 1
        if inverted:
            n_line, n_data, n_dec, i_line, i_data, i_dec = other[1], other[2], other[3], line, data, decoded
        else:
            n_line, n_data, n_dec, i_line, i_data, i_dec = line, data, decoded, other[1], other[2], other[3]
        if bytes(b ^ 0xFF for b in n_data) != i_data:
            self.error(f"lines {n_line}/{i_line}: 0x{normal_id + 1:03X} {i_data.hex()} is not "
                       f"the NOT of 0x{normal_id:03X} {n_data.hex()}")
        for name, value in n_dec.items():
            inv = i_dec.get(name + "_inv")
            if inv is None:
                self.error(f"line {i_line}: no signal {name}_inv in the inverted frame")
                continue
            if Decimal(inv.phys_value) != Decimal(value.phys_value):
                self.error(f"lines {n_line}/{i_line}: {name}_inv is {inv.phys_value}, "
                           f"{name} is {value.phys_value}")
            n_text = value.signal.values.get(int(value.raw_value))
            i_text = inv.signal.values.get(int(inv.raw_value))
            if n_text != i_text:
                self.error(f"lines {n_line}/{i_line}: {name} reads {n_text!r}, "
                           f"{name}_inv {i_text!r}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dbc", required=True)
    ap.add_argument("--log", required=True)
    ap.add_argument("--codec", required=True, help="the output of plc-dbc --decode LOG")
    ap.add_argument("--all-messages", action="store_true")
    args = ap.parse_args()
    try:
        db = canmatrix.formats.loadp_flat(args.dbc)
        frames = read_log(args.log)
        codec, refused = read_codec(args.codec)
    except (OSError, ValueError, KeyError) as e:
        print(f"dbc_compare: {e}", file=sys.stderr)
        return 2
    if db is None or not db.frames:
        print(f"dbc_compare: {args.dbc}: no message read", file=sys.stderr)
        return 2
    cmp = Compare(db, codec)
    cmp.errors.extend(refused)
    for line, can_id, data in frames:
        cmp.frame(line, can_id, data)
    extra = sorted(set(codec) - {f[0] for f in frames})
    if extra:
        cmp.error(f"the codec decoded lines that hold no frame here: {extra[:SHOWN]}")
    if not frames:
        cmp.error(f"{args.log}: no frame")
    if args.all_messages:
        missing = sorted(f.name for f in db.frames if f.name not in cmp.seen)
        if missing:
            cmp.error(f"messages of the DBC not in the log: {missing}")
    print(f"dbc_compare: {len(frames)} frames, {cmp.signals} signals, {cmp.pairs} pairs "
          f"compared, {len(cmp.pending)} half without partner at the end ({args.log})")
    for e in cmp.errors[:SHOWN]:
        print(f"  {e}")
    if len(cmp.errors) > SHOWN:
        print(f"  ... and {len(cmp.errors) - SHOWN} more")
    return 1 if cmp.errors else 0


if __name__ == "__main__":
    sys.exit(main())
