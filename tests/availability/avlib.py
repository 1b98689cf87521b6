"""Shared pieces of the availability campaign.

Scenario files for build/bin/sim are written here (TOML, sim/scenario.hpp),
the simulator is run on them, and its two output lines are parsed:
  --truth   `sim: NAME: truth: every check passed | first failed CHECK at T s,
             cycle N, value V (bound B); peak joint velocity R (joint j), peak
             joint acceleration R (joint j) of their bounds[, before ...]`
  summary   `sim: NAME: expected ...; observed ...; peak TCP ... -> PASS|FAIL`
The truth is the simulator's own computation (its kinematics, its geometry,
on the samples as sent) of the checks on every cycle before the PLC first
took torque away; the PLC's behaviour is read from the STO pairs the drives
accepted. Python 3.11 standard library only.
"""
from __future__ import annotations

import math
import re
import subprocess
import tomllib
from dataclasses import dataclass, field

# ----------------------------------------------------------------- the cell


@dataclass
class Cell:
    path: str
    period_ms: float
    dh: list  # (a, alpha_rad, d, theta_offset_rad)
    tool: tuple
    q_min: list
    q_max: list
    qdot_max: list  # rad/s
    qddot_max: list  # rad/s^2
    tcp_max: float
    stop_time: float
    min_distance: float
    max_rel_velocity: float
    qdot_ub: list = field(default_factory=list)  # eq. (1), rad/s
    qddot_ub: list = field(default_factory=list)  # eq. (2), rad/s^2


def load_cell(path: str) -> Cell:
    """The cell file, and eq. (1)/(2) on its own (numeric Jacobian at q_ref)."""
    with open(path, "rb") as f:
        c = tomllib.load(f)
    r, lim = c["robot"], c["limits"]
    rad = math.radians
    cell = Cell(
        path=path,
        period_ms=float(c["cycle"]["period_ms"]),
        dh=[(row["a_m"], rad(row["alpha_deg"]), row["d_m"], rad(row["theta_offset_deg"]))
            for row in r["dh"]],
        tool=tuple(r["tool_m"]),
        q_min=[rad(x) for x in r["q_min_deg"]],
        q_max=[rad(x) for x in r["q_max_deg"]],
        qdot_max=[rad(x) for x in r["qdot_max_deg_s"]],
        qddot_max=[rad(x) for x in r["qddot_max_deg_s2"]],
        tcp_max=float(lim["tcp_speed_max_m_s"]),
        stop_time=float(lim["stop_time_s"]),
        min_distance=float(lim.get("min_distance_m", lim["stop_time_s"] * lim["tcp_speed_max_m_s"])),
        max_rel_velocity=float(lim.get("max_rel_velocity_m_s", lim["tcp_speed_max_m_s"])),
    )
    q_ref = [rad(x) for x in r["q_ref_deg"]]
    base = tcp(cell, q_ref)
    h = 1e-7
    for k in range(6):
        q = list(q_ref)
        q[k] += h
        p = tcp(cell, q)
        lever = math.dist(p, base) / h
        ub = cell.qdot_max[k] if lever < 1e-12 else min(cell.qdot_max[k], cell.tcp_max / lever)
        cell.qdot_ub.append(ub)
        cell.qddot_ub.append(min(cell.qddot_max[k], ub / cell.stop_time))
    return cell


_CELLS: dict = {}


def load_cell_cached(path: str) -> Cell:
    if path not in _CELLS:
        _CELLS[path] = load_cell(path)
    return _CELLS[path]


def _mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def tcp(cell: Cell, q) -> tuple:
    """TCP position (classic DH, docs/CONFIG.md), for placing world-frame waypoints."""
    t = [[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1.0]]
    for (a, al, d, th0), qi in zip(cell.dh, q):
        th = qi + th0
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(al), math.sin(al)
        t = _mul(t, [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                     [0, sa, ca, d], [0, 0, 0, 1.0]])
    return tuple(t[i][3] + sum(t[i][j] * cell.tool[j] for j in range(3)) for i in range(3))


# ----------------------------------------------------------------- TOML


def _num(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    s = f"{x:.6f}".rstrip("0")
    return s + "0" if s.endswith(".") else s


def _val(v) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_val(x) for x in v) + "]"
    return _num(v)


def scenario_toml(name: str, description: str, expect: str, cell: str, start_q_deg, phases,
                  check: str | None = None, comment: str = "") -> str:
    """A scenario file (sim/scenario.hpp). phases: dicts of phase keys."""
    out = [f"# {line}".rstrip() for line in comment.splitlines()] if comment else []
    out += [f"name = {_val(name)}", f"description = {_val(description)}", f"expect = {_val(expect)}"]
    if check:
        out.append(f"check = {_val(check)}")
    out += [f"cell = {_val(cell)}", f"start_q_deg = {_val(list(start_q_deg))}", ""]
    for p in phases:
        out.append("[[phase]]")
        for k, v in p.items():
            out.append(f"{k} = {_val(v)}")
        out.append("")
    return "\n".join(out)


POWER_UP = [{"kind": "hold", "label": "power-up", "duration_s": 0.2},
            {"kind": "reset", "duration_s": 0.05}]

# ----------------------------------------------------------------- running sim

TRUTH = re.compile(r"^sim: (\S+): truth: (every check passed|first failed (\S+) at ([\d.]+) s, "
                   r"cycle (\d+), value (\S+) \(bound (\S+)\)); peak joint velocity (\S+) "
                   r"\(joint (\d+)\), peak joint acceleration (\S+) \(joint (\d+)\) of their "
                   r"bounds; peak TCP (\S+) m/s, min distance (\S+) m, max approach (\S+) m/s")
SUMMARY = re.compile(r"^sim: (\S+): expected (.+?); observed (.+); peak TCP ([-\d.na]+) m/s, "
                     r"min distance ([-\d.na]+) m, max approach ([-\d.na]+) m/s; (\d+) cycles "
                     r"-> (PASS|FAIL)(.*)$")
TRIP = re.compile(r"trip (\S+) at ([\d.]+) s, cycle (\d+) \(counter \d+\), PLC state (\S+), "
                  r"value (\S+) \(bound (\S+)\)")
OFF = re.compile(r"torque off without trip \((\S+)\) at ([\d.]+) s, cycle (\d+)")
LATE = re.compile(r"sim: (\d+) cycles released late by the timer")
STOP = re.compile(r"standstill ([\d.]+) s after")


@dataclass
class Outcome:
    """One run of the simulator, as its output lines tell it."""
    ok: bool = False  # both lines found, exit status 0 or 1
    error: str = ""
    truth_check: str = ""  # "" = every check passed (the simulator's own computation)
    truth_cycle: int = -1
    truth_time: float = math.nan
    truth_value: float = math.nan
    truth_bound: float = math.nan
    peak_jvel: float = math.nan
    peak_jvel_joint: int = 0
    peak_jacc: float = math.nan
    peak_jacc_joint: int = 0
    truth_tcp: float = math.nan  # the three on the same cycles as the truth
    truth_dmin: float = math.nan
    truth_approach: float = math.nan
    tripped: bool = False
    trip_check: str = ""  # the simulator's attribution ("unknown": none failed up to the trip)
    trip_cycle: int = -1
    trip_time: float = math.nan
    trip_state: str = ""
    torque_off: bool = False
    released: bool = True
    peak_tcp: float = math.nan
    min_distance: float = math.nan
    max_approach: float = math.nan
    cycles: int = 0
    verdict: str = ""
    why: str = ""
    late: int = 0
    stop_s: float = math.nan  # from the trip (or torque off) to standstill
    summary: str = ""
    truth_line: str = ""


def parse(text: str) -> Outcome:
    o = Outcome()
    for line in text.splitlines():
        line = line.strip()
        m = TRUTH.match(line)
        if m:
            o.truth_line = line
            if m.group(3):
                o.truth_check, o.truth_time, o.truth_cycle = m.group(3), float(m.group(4)), int(m.group(5))
                o.truth_value, o.truth_bound = float(m.group(6)), float(m.group(7))
            o.peak_jvel, o.peak_jvel_joint = float(m.group(8)), int(m.group(9))
            o.peak_jacc, o.peak_jacc_joint = float(m.group(10)), int(m.group(11))
            o.truth_tcp, o.truth_dmin, o.truth_approach = (float(m.group(i)) for i in (12, 13, 14))
            continue
        m = LATE.match(line)
        if m:
            o.late = int(m.group(1))
            continue
        m = SUMMARY.match(line)
        if m:
            o.summary = line
            observed = m.group(3)
            o.peak_tcp, o.min_distance, o.max_approach = (float(m.group(i)) for i in (4, 5, 6))
            o.cycles, o.verdict, o.why = int(m.group(7)), m.group(8), m.group(9).lstrip(": ")
            o.released = "torque never released" not in observed
            t = TRIP.search(observed)
            if t:
                o.tripped = True
                o.trip_check, o.trip_time, o.trip_cycle, o.trip_state = (
                    t.group(1), float(t.group(2)), int(t.group(3)), t.group(4))
            st = STOP.search(observed)
            o.stop_s = float(st.group(1)) if st else math.nan
            off = OFF.search(observed)
            if off:
                o.torque_off = True
    o.ok = bool(o.summary and o.truth_line)
    if not o.ok:
        o.error = "no summary or no truth line in the simulator's output"
    return o


def run_sim(sim: str, scenario: str, config: str | None = None, extra=(), timeout=None) -> Outcome:
    cmd = [sim, "--scenario", scenario, "--fast", "--truth", *extra]
    if config:
        cmd += ["--config", config]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        o = Outcome()
        o.error = f"timeout after {timeout} s"
        return o
    o = parse(p.stdout + "\n" + p.stderr)
    if p.returncode not in (0, 1):
        o.ok = False
        o.error = f"exit {p.returncode}: {p.stderr.strip()[-300:]}"
    return o


def classify(o: Outcome) -> str:
    """What the run says about the PLC, against the simulator's truth:
      correct_no_trip   every check passed and the PLC did not trip
      correct_trip      a check failed and the PLC tripped on that very cycle
      false_trip        the PLC tripped with every check passing up to its trip cycle
      missed_trip       a check failed and the PLC did not trip
      late_trip         a check failed and the PLC tripped, but on a later cycle
      correct_no_release  the PLC never released torque, and a check failed
      no_release        the PLC never released torque though every check passed
      torque_off        torque went off without a trip (not expected in this campaign)
      error             the run did not complete
    """
    if not o.ok:
        return "error"
    if not o.released:  # safe, and right when a check failed; for a nominal run, no availability
        return "correct_no_release" if o.truth_check else "no_release"
    if o.tripped:
        if o.trip_check == "unknown" or not o.truth_check or o.truth_cycle > o.trip_cycle:
            return "false_trip"
        return "correct_trip" if o.truth_cycle == o.trip_cycle else "late_trip"
    if o.truth_check:
        return "missed_trip"
    if o.torque_off:
        return "torque_off"
    return "correct_no_trip"

# ----------------------------------------------------------------- the walk-through

HOME_Q_DEG = (0.0, 30.0, -5.0, -45.0, -30.0, 0.0)  # the demo's start: TCP 1.72 m out, 1.03 m up


def _at(home, d):
    return [round(home[i] + d[i], 6) for i in range(3)]


def walkthrough_block(home, first: bool, speeds=(1.2, 1.0, 1.0)):
    """About a minute of walk-through teaching in the world frame around @p home
    (so that nothing drifts, however often it repeats): a horizontal raster of
    spraying strokes, a vertical raster, the gun pulled back towards the robot's
    body (to about 0.50 m from capsules 1-3, the bound being 0.455 m) and
    guided out again, and the taught raster played back. The first block
    records the raster (the program the later blocks play back). @p speeds: the
    horizontal raster's, the vertical raster's and the diagonal strokes' (m/s)."""
    v1, v2, v3 = speeds
    raster_y = [(0, 0.4, 0), (0, -0.4, 0), (0, -0.4, -0.15), (0, 0.4, -0.15), (0, 0.4, -0.30),
                (0, -0.4, -0.30), (0, 0, 0)]
    raster_z = [(0, -0.3, 0.2), (0, -0.3, -0.35), (0, -0.15, -0.35), (0, -0.15, 0.2), (0, 0, 0.2),
                (0, 0, -0.35), (0, 0.15, -0.35), (0, 0.15, 0.2), (0, 0.3, 0.2), (0, 0.3, -0.35),
                (0, 0, 0)]
    # Never out from home along +x: the arm is near its stretch there, where the
    # elbow (joint 3) must accelerate past its eq. (2) bound for a small TCP move.
    diagonal = [(-0.1, 0.35, 0.15), (-0.25, -0.35, -0.25), (-0.05, 0.3, -0.3), (-0.2, -0.3, 0.15),
                (0, 0, 0)]
    pb = [
        {"kind": "strokes", "label": "horizontal raster", "frame": "world", "speed_m_s": v1,
         "path_accel_m_s2": 2.5, "waypoints_m": [_at(home, w) for w in raster_y], "record": first},
        {"kind": "hold", "label": "look at the work", "duration_s": 1.0},
        {"kind": "strokes", "label": "vertical raster", "frame": "world", "speed_m_s": v2,
         "path_accel_m_s2": 1.5, "waypoints_m": [_at(home, w) for w in raster_z]},
        {"kind": "strokes", "label": "diagonal strokes", "frame": "world", "speed_m_s": v3,
         "path_accel_m_s2": 2.0, "dwell_s": 0.2, "waypoints_m": [_at(home, w) for w in diagonal]},
        {"kind": "strokes", "label": "pulled back towards the body", "frame": "world",
         "speed_m_s": 0.3, "path_accel_m_s2": 1.0, "waypoints_m": [_at(home, (-0.56, 0, 0))]},
        {"kind": "hold", "label": "close to the body", "duration_s": 0.5},
        {"kind": "strokes", "label": "out again", "frame": "world", "speed_m_s": 0.7,
         "path_accel_m_s2": 1.2, "waypoints_m": [_at(home, (0, 0, 0))]},
        {"kind": "playback", "label": "the taught raster played back", "program": "taught"},
        {"kind": "hold", "label": "pause", "duration_s": 1.0},
    ]
    return pb


def walkthrough(cell: Cell, blocks: int, name: str, cell_path: str, block_s: float = 0.0,
                pause_s: float = 0.0, speeds=(1.2, 1.0, 1.0)) -> str:
    """Power-up, then @p blocks blocks of walk-through (walkthrough_block), then
    the operator holds still for @p pause_s (to round the run to a length)."""
    home = tcp(cell, [math.radians(x) for x in HOME_Q_DEG])
    phases = list(POWER_UP)
    for i in range(blocks):
        phases += walkthrough_block(home, first=(i == 0), speeds=speeds)
    if pause_s > 0.0:
        phases.append({"kind": "hold", "label": "a last pause", "duration_s": round(pause_s, 3)})
    length = f" of about {block_s:.1f} s" if block_s else ""
    return scenario_toml(
        name, f"{blocks} blocks{length} of walk-through: rasters at up to 1.2 m/s, the gun "
              "pulled back to the body and out again, the taught raster played back",
        "no_trip", cell_path, HOME_Q_DEG, phases,
        comment="Generated by tests/availability/avlib.py (walkthrough): nominal walk-through\n"
                "teaching within every limit, repeated; the PLC must never trip.")


def block_seconds(sim: str, cell: Cell, cell_path: str, tmpdir: str,
                  speeds=(1.2, 1.0, 1.0)) -> float:
    """How long one block lasts on @p cell (its phases end when their motion is
    done): two blocks run minus one (the first records, the second plays back)."""
    lengths = []
    for n in (1, 2):
        tag = "_".join(f"{x:g}" for x in speeds)
        path = f"{tmpdir}/calibrate_{tag}_{n}.toml"
        with open(path, "w") as f:
            f.write(walkthrough(cell, n, f"calibrate_{n}", cell_path, speeds=speeds))
        o = run_sim(sim, path, config=cell_path)
        if not o.ok or o.tripped:
            raise RuntimeError(f"calibration run of {n} block(s) failed: {o.summary or o.error}")
        lengths.append(o.cycles * cell.period_ms * 1e-3)
    return lengths[1] - lengths[0]


def walkthrough_for(sim: str, cell: Cell, cell_path: str, tmpdir: str, duration_s: float,
                    name: str, speeds=(1.2, 1.0, 1.0)) -> tuple[str, int, float]:
    """A walk-through of @p duration_s of phases on @p cell: (TOML, blocks, block_s);
    @p speeds as for walkthrough_block."""
    block_s = block_seconds(sim, cell, cell_path, tmpdir, speeds)
    # Half a second more: the block length is measured to a few cycles only.
    motion_s = duration_s + 0.5 - sum(p["duration_s"] for p in POWER_UP)
    blocks = max(1, int(motion_s // block_s))
    pause = max(0.0, motion_s - blocks * block_s)
    return walkthrough(cell, blocks, name, cell_path, block_s, pause, speeds), blocks, block_s
