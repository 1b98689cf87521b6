#!/usr/bin/env python3
"""Write the binary seed inputs of the srdo and link harnesses.

    python3 tests/fuzz/make_seeds.py        (from the repository root)

The seeds are committed under tests/fuzz/corpus/<harness>/; this script is how
they were made, and remakes them if a harness's input layout changes. The
frames come from can_protocol/ICD.md (its worked example) and from a real bus
log of the shipped cell (tests/fuzz/corpus/bus_log/nominal_strokes_head.log,
the first cycles of `make demo`'s nominal scenario). The text seeds (cell
files, bus log lines) are plain copies and not written here.

Input layouts (see the harness sources, which are the reference):
  srdo: u16 srvt_us, u16 sct_us/8, u8 setup (bit 0: STO receiver), u32 start_us,
        then operations: u8 op, u16 time step, and op % 8 decides the rest:
          0 raw frame:     u8 id selector (< 0xC0: 0x101 + sel % 16), u16 raw id,
                           u8 flags (used when top 2 bits set), u8 len, data
          1 encoder pair:  u8 axis-1, u32 position, u16 velocity, u8 counter
                           (< 0x80: the next one), u8 order, u16 gap
          4 damaged pair:  as 1, with u8 where, u8 mask before order and gap
          2 handle pair:   u8 enabling, u8 buttons, u8 counter, u8 order, u16 gap
          3 STO pair:      u8 command, u8 state, u8 counter, u8 order, u16 gap
          5, 6 poll;  7 reset: u8 which (>= 0x80 all, else index % 9)
        an op with its top nibble 0xF steps time back instead of forward.
  link: u8 selector (bit 0 from A, bit 1 any ID, bit 2 0x182), u8 flags, u8 len,
        u32 id, 64 data bytes.
"""
import pathlib
import re
import struct
import sys

ROOT = pathlib.Path(__file__).resolve().parent
CORPUS = ROOT / "corpus"


# The ICD's CRC as the third-party producer (written from the ICD alone) has it.
sys.path.insert(0, str(ROOT.parent / "thirdparty"))
from icd_producer import crc8_autosar  # noqa: E402


def icd_crc(cob_id: int, payload: bytes) -> int:
    return crc8_autosar(bytes([cob_id & 0xFF, cob_id >> 8]) + payload)


# ICD worked example: axis 1, 1570796 urad, -1234 mrad/s, counter 7.
_ex = struct.pack("<ihB", 1570796, -1234, 7)
assert bytes(_ex + bytes([icd_crc(0x103, _ex)])).hex().upper() == "ECF717002EFB07EC"


def header(srvt_us=2000, sct_us=10000, sto=True, start_us=1_000_000):
    return struct.pack("<HHBI", srvt_us, sct_us // 8, 1 if sto else 0, start_us)


def op(kind, step, back=False):
    return struct.pack("<BH", (0xF0 if back else 0) | kind, step)


def encoder(axis, pos, vel, counter_sel=0, order=0, gap=10, step=0):
    return op(1, step) + struct.pack("<BihBBH", axis - 1, pos, vel, counter_sel, order, gap)


def damaged(axis, pos, vel, where, mask, counter_sel=0, order=0, gap=10, step=0):
    return op(4, step) + struct.pack("<BihBBBBH", axis - 1, pos, vel, counter_sel, where, mask,
                                     order, gap)


def handle(enabling=1, buttons=1, counter_sel=0, order=0, gap=10, step=0):
    return op(2, step) + struct.pack("<BBBBH", enabling, buttons, counter_sel, order, gap)


def sto(command=0xA5, state=0, counter_sel=0, order=0, gap=0, step=0):
    return op(3, step) + struct.pack("<BBBBH", command, state, counter_sel, order, gap)


def raw(cob_id, data: bytes, step=0, flags=0, back=False):
    sel = cob_id - 0x101 if 0x101 <= cob_id <= 0x110 and not flags else 0xC0
    fl = 0xC0 | flags if flags else 0
    return op(0, step, back) + struct.pack("<BHBB", sel, cob_id, fl, len(data)) + data


def poll(step):
    return op(5, step)


def reset(which=0x80, step=0):
    return op(7, step) + bytes([which])


def cycle(k, positions, step_to_cycle=3900):
    """One 4 ms cycle as the drives and the handle send it, counters in sequence."""
    out = handle(step=step_to_cycle)
    for axis in range(1, 7):
        out += encoder(axis, positions[axis - 1] + 100 * k, -5 * axis, step=10)
    return out + sto(step=300)


def log_frames(path):
    """(time_us, cob_id, data) of every classic standard frame of a candump log."""
    frames = []
    for line in path.read_text().splitlines():
        m = re.match(r"\((\d+)\.(\d{6})\) \S+ ([0-9A-F]{3})#([0-9A-F]*)$", line)
        if m:
            t = int(m.group(1)) * 1_000_000 + int(m.group(2))
            frames.append((t, int(m.group(3), 16), bytes.fromhex(m.group(4))))
    return frames


def srdo_seeds():
    seeds = {}
    home = [0, 157079, -78539, 0, 314159, 0]
    seeds["nominal_cycles"] = header() + b"".join(cycle(k, home) for k in range(4))
    # The real frames of a recorded run, with their recorded time steps.
    frames = log_frames(CORPUS / "bus_log" / "nominal_strokes_head.log")
    body, last = b"", frames[0][0]
    for t, cob, data in frames:
        body += raw(cob, data, step=min(t - last, 0xFFFF))
        last = t
    seeds["recorded_log"] = header(start_us=frames[0][0] & 0xFFFFFFFF) + body
    # Faults the ICD names: skipped and repeated counters, a damaged pair,
    # duplicate halves, SRVT and SCT timeouts, a reset, time running back.
    faults = header() + cycle(0, home)
    faults += encoder(1, 1000, 0, counter_sel=0x85)              # skipped counter
    faults += encoder(2, 1000, 0, counter_sel=0x80)              # (likely) wrong
    faults += damaged(3, 2000, 7, where=2, mask=0x10)            # not inverted
    faults += damaged(4, 2000, 7, where=1, mask=0x01) + damaged(4, 0, 0, where=9, mask=0x01)
    faults += raw(0x103, bytes(8), step=5) + raw(0x103, bytes(8), step=5)   # duplicate half
    faults += raw(0x105, bytes(4), step=5)                       # wrong DLC
    faults += raw(0x105, bytes(8), step=5, flags=0x02)           # remote frame
    faults += raw(0x123, bytes(8), step=5, flags=0x01)           # extended ID
    faults += raw(0x001, bytes(8), step=5, flags=0x04)           # error frame
    faults += handle(enabling=3, step=100) + handle(buttons=0x05, step=100)  # invalid content
    faults += sto(state=7, step=100)
    faults += poll(30000) + poll(2500)                           # SCT and SRVT pass
    faults += reset(0x80, step=10) + cycle(1, home)
    faults += reset(3, step=10) + encoder(4, 5, 5, counter_sel=0xC3, gap=3000)  # gap > SRVT
    faults += raw(0x107, bytes(8), step=3000, back=True) + cycle(2, home)
    seeds["icd_faults"] = faults
    # SRVT 0 is refused: no receiver, every frame is foreign.
    seeds["refused_config"] = header(srvt_us=0) + cycle(0, home)
    # Counters wrapping 255 -> 0.
    wrap = header(sto=False) + encoder(1, 1, 1, counter_sel=0xFE)
    for _ in range(3):
        wrap += encoder(1, 1, 1, step=4000)
    seeds["counter_wrap"] = wrap
    return seeds


def link_frame(from_a, counter, bits, state, vote, signature):
    cob = 0x181 if from_a else 0x182
    body = bytes([counter, bits, state | (4 if vote else 0)]) + struct.pack("<I", signature)
    return cob, body + bytes([icd_crc(cob, body)])


def link_input(sel, flags, length, cob, data):
    return struct.pack("<BBBI", sel, flags, length, cob) + data.ljust(64, b"\0")


def link_seeds():
    seeds = {}
    cob, d = link_frame(True, 7, 0x7F, 0, True, 0x1A2B3C4D)
    seeds["a_all_safe"] = link_input(1, 0, 8, cob, d)
    cob, d = link_frame(False, 255, 0x5F, 1, False, 0xCAFEF00D)
    seeds["b_tcp_tripped"] = link_input(4, 0, 8, cob, d)
    cob, d = link_frame(True, 0, 0x00, 3, False, 0)
    seeds["a_startup"] = link_input(1, 0, 8, cob, d)
    bad = bytearray(d)
    bad[7] ^= 0xFF
    seeds["a_bad_crc"] = link_input(1, 0, 8, cob, bytes(bad))
    seeds["a_as_b"] = link_input(0, 0, 8, cob, d)                 # wrong channel
    seeds["a_extended"] = link_input(3, 0x01, 8, cob, d)          # extended, any ID
    seeds["a_short"] = link_input(1, 0, 4, cob, d)                # wrong DLC
    return seeds


def main():
    for harness, seeds in (("srdo", srdo_seeds()), ("link", link_seeds())):
        out = CORPUS / harness
        out.mkdir(parents=True, exist_ok=True)
        for name, data in seeds.items():
            (out / name).write_bytes(data)
        print(f"{out.relative_to(ROOT.parent.parent)}: {len(seeds)} seeds")


if __name__ == "__main__":
    main()
