"""Randomized scenarios for the availability campaign.

Each generator takes a random.Random and returns a Run: the scenario text and
what it is meant to show. Everything is drawn from that one generator, so a
run is reproduced by its seed string alone (random.Random(str) is stable
across Python versions 3.2+).

Nominal runs ("nominal:<i>"), one of:
  strokes      walk-through teaching (admittance, virtual operator) along random
               strokes at up to 1.2 m/s (TCP peaks up to about 0.95 of 1.30 m/s)
  profile      programmed joint motion: some joints ramped to up to 0.95 of their
               eq. (1) bound at up to 0.85 of their eq. (2) bound (the velocity
               quantum of 1 mrad/s adds up to 0.25 rad/s^2, i.e. 3-10 % of the
               bound, to the sampled acceleration), then back to rest
  move_to      joint-space moves (minimum jerk) to random targets at up to 0.85
               of the bounds
  approach     the gun pulled back towards the robot's body to no closer than about
               0.48 m (bound 0.455 m) and out again
  teach        strokes recorded, then played back
The truth (the simulator's own checks) must pass on every cycle; a candidate
whose truth fails is no nominal run: it is kept as a "rejected candidate"
(the PLC must then trip on the very cycle of the failure, like a violating
run), and the next attempt of the same index is drawn.

Violating runs ("violating:<i>"): after a random nominal prefix (a hold and
perhaps strokes, 0.3 to about 3 s), one of:
  tcp_speed           a sweep at 1.30 m/s x (1 + margin)
  joint_velocity      one joint driven to its eq. (1) bound x (1 + margin)
  joint_acceleration  one joint accelerated to its eq. (2) bound x (1 + margin)
  min_distance        the gun pulled back until 0.455 m x (1 - margin) would be reached
  approach_velocity   the elbow swung at the operator at 0.60 m/s x (1 + margin)
                      (variant cell sim/scenarios/cells/ga_ol_strict_approach.toml)
  estop               the e-stop pressed at a random moment of a stroke
with margin 5 % to 40 % (approach: 5 % to 15 %, as joint 2 must stay inside
its own bound). The margin is what the motion would reach if nothing stopped
it; the PLC must trip on the first cycle on which the simulator's truth fails,
whichever check that is (a joint driven past its bound may take the TCP past
1.30 m/s first, for instance).
"""
from __future__ import annotations

import math
import random
from dataclasses import dataclass

import avlib

SHIPPED = "config/ga_ol.toml"
STRICT = "sim/scenarios/cells/ga_ol_strict_approach.toml"
D = math.degrees


@dataclass
class Run:
    run_id: str  # "nominal:17", "violating:3"
    seed: str  # the random.Random seed string that produced it
    family: str  # "nominal" | "violating"
    kind: str  # generator kind (strokes, profile, ..., tcp_speed, ...)
    intended: str  # check meant to fail ("" for nominal)
    margin: float  # beyond the bound (violating), or the level aimed at (nominal)
    cell: str
    text: str  # the scenario TOML


def _r(x, n=4):
    return round(x, n)


def _start_near_home(rng: random.Random, spread=1.0):
    """Around the demo's start (HOME_Q_DEG): any base angle within +-60 deg, the
    arm a little more or less raised, the wrist kept away from its singularity
    (q5 = 0), where holding the gun's orientation spins joints 4 and 6 up to
    their drives' limit of 450 deg/s^2, which is also their eq. (2) bound."""
    h = avlib.HOME_Q_DEG
    lo = (-60, -5, -5, -10, -8, -30)
    hi = (60, 3, 5, 10, 8, 30)
    return [_r(h[k] + spread * rng.uniform(lo[k], hi[k]), 3) for k in range(6)]


def _stroke_legs(rng: random.Random, n: int, length=(0.15, 0.9), back_max=0.12):
    """Relative waypoints: random legs, mostly horizontal (spraying strokes), with
    some height change and a little -x; never out along +x from the start (the
    arm is near its stretch there, where the elbow must accelerate past its
    eq. (2) bound for a small TCP move)."""
    pts, p = [], [0.0, 0.0, 0.0]
    for _ in range(n):
        ang = rng.uniform(-0.6, 0.6) + (math.pi if rng.random() < 0.5 else 0.0)
        ln = rng.uniform(*length)
        y = max(-0.5, min(0.5, p[1] + ln * math.cos(ang)))
        z = max(-0.25, min(0.2, p[2] + ln * math.sin(ang)))
        x = -rng.uniform(0.0, back_max)
        p = [x, y, z]
        pts.append([_r(c) for c in p])
    if rng.random() < 0.5:
        pts.append([0.0, 0.0, 0.0])
    return pts


def _strokes_phase(rng, label, vmax=1.2, legs=None, record=False, amax=1.6):
    v = rng.uniform(0.3, vmax)
    p = {"kind": "strokes", "label": label, "speed_m_s": _r(v, 3),
         "path_accel_m_s2": _r(rng.uniform(0.6, amax), 3),
         "waypoints_m": legs if legs is not None else _stroke_legs(rng, rng.randint(1, 5))}
    if rng.random() < 0.3:
        p["dwell_s"] = _r(rng.uniform(0.0, 0.4), 3)
    if record:
        p["record"] = True
    return p


def _hold(label, s):
    return {"kind": "hold", "label": label, "duration_s": _r(max(0.004, s), 3)}


def _localize(phases, start):
    """The generators write stroke waypoints as if the base were at 0 deg: x out
    from the base (radial), y across (tangential), z up. Turn them by the TCP's
    azimuth at the start, so that a "horizontal stroke" is one across the arm
    (a straight line along world y would stretch an arm turned by 60 deg)."""
    cell = avlib.load_cell_cached(SHIPPED)
    p = avlib.tcp(cell, [math.radians(x) for x in start])
    phi = math.atan2(p[1], p[0])
    c, s = math.cos(phi), math.sin(phi)
    out = []
    for ph in phases:
        if ph["kind"] == "strokes" and ph.get("frame", "relative") == "relative":
            ph = dict(ph, waypoints_m=[[_r(c * w[0] - s * w[1]), _r(s * w[0] + c * w[1]), w[2]]
                                       for w in ph["waypoints_m"]])
        out.append(ph)
    return out


def _toml(run_id, kind, expect, cell, start, phases, check=None, note=""):
    name = run_id.replace(":", "_")
    return avlib.scenario_toml(name, f"{kind}: {note}" if note else kind, expect, cell, start,
                               avlib.POWER_UP + _localize(phases, start), check=check,
                               comment=f"Generated by tests/availability/randomized.py: {run_id}")


# ----------------------------------------------------------------- nominal

NOMINAL_KINDS = ("strokes", "strokes", "profile", "move_to", "approach", "teach")


def _profile_nominal(rng, cell, start):
    """Some joints ramped up, held at speed, and brought back to rest, each
    within its room: joint 1 up to 60 deg and joint 6 up to 120 deg (the
    operator turns with joint 1, and the handle lies on joint 6's axis: the
    distance to the body does not change), joint 4 up to 40 deg, the others
    up to 15 deg (they change the distance)."""
    joints = rng.sample(range(6), rng.randint(1, 3))
    lead = rng.choice(joints)
    speed, accel, jerk = [0.0] * 6, [0.0] * 6, [0.0] * 6
    q = [math.radians(x) for x in start]
    plan = {}
    for k in joints:
        level = rng.uniform(0.5, 0.95) if k == lead else rng.uniform(0.05, 0.3)
        a = rng.uniform(0.3, 0.85) * cell.qddot_ub[k]
        room = math.radians({0: 60, 3: 40, 5: 120}.get(k, 15))
        v = min(level * cell.qdot_ub[k], 0.9 * math.sqrt(room * a))  # up and down within the room
        hold = max(0.0, (room - v * v / a) / v)  # at speed for at most this long
        plan[k] = (v, a, hold)
    hold_s = rng.uniform(0.0, min(p[2] for p in plan.values()))
    for k, (v, a, _) in plan.items():
        room_up, room_down = cell.q_max[k] - q[k], q[k] - cell.q_min[k]
        sign = 1.0 if room_up >= room_down else -1.0
        speed[k] = _r(sign * D(v))
        accel[k] = _r(D(a))
        jerk[k] = _r(D(a) * rng.uniform(4, 20)) if rng.random() < 0.8 else 0.0
    up_s = max(v / a + (a / math.radians(jerk[k]) if jerk[k] else 0.0)
               for k, (v, a, _) in plan.items())
    return [{"kind": "joint_profile", "label": "up to speed", "duration_s": _r(up_s + hold_s, 3),
             "speed_deg_s": speed, "accel_deg_s2": accel, "jerk_deg_s3": jerk},
            {"kind": "joint_profile", "label": "back to rest", "duration_s": _r(up_s + 0.3, 3),
             "speed_deg_s": [0.0] * 6, "accel_deg_s2": accel, "jerk_deg_s3": jerk}]


def nominal(index: int, attempt: int, base_seed: str) -> Run:
    seed = f"{base_seed}:nominal:{index}:{attempt}"
    rng = random.Random(seed)
    cell = avlib.load_cell_cached(SHIPPED)
    kind = rng.choice(NOMINAL_KINDS)
    rid = f"nominal:{index}"
    start = _start_near_home(rng)
    phases = [_hold("at rest", rng.uniform(0.0, 0.5))] if rng.random() < 0.5 else []
    if kind == "strokes":
        for i in range(rng.randint(1, 3)):
            phases.append(_strokes_phase(rng, f"strokes {i + 1}"))
            if rng.random() < 0.4:
                phases.append(_hold("pause", rng.uniform(0.1, 0.6)))
    elif kind == "profile":
        base = rng.choice([(0, 30, -5, -45, -30, 0), (0, 10, 0, 0, 30, 0), (0, 30, -5, -150, 0, 0),
                           (0, -10, 10, 0, 20, 0)])
        start = [_r(base[k] + rng.uniform(-10, 10), 3) for k in range(6)]
        phases += _profile_nominal(rng, cell, start)
    elif kind == "move_to":
        q = start
        for i in range(rng.randint(1, 3)):
            q = _start_near_home(rng, 0.8)
            phases.append({"kind": "move_to", "label": f"move {i + 1}", "target_deg": q,
                           "speed_fraction": _r(rng.uniform(0.3, 0.85), 3)})
    elif kind == "approach":
        d = rng.uniform(0.1, 0.5)
        lat = [_r(rng.uniform(-0.1, 0.1)), _r(rng.uniform(-0.1, 0.1))]
        phases.append({"kind": "strokes", "label": "pulled back towards the body",
                       "speed_m_s": _r(rng.uniform(0.1, 0.5), 3),
                       "path_accel_m_s2": _r(rng.uniform(0.5, 1.5), 3),
                       "waypoints_m": [[_r(-d), lat[0], lat[1]]]})
        phases.append(_hold("close", rng.uniform(0.0, 0.5)))
        phases.append({"kind": "strokes", "label": "out again", "speed_m_s": _r(rng.uniform(0.2, 0.7), 3),
                       "path_accel_m_s2": _r(rng.uniform(0.5, 1.2), 3),
                       "waypoints_m": [[_r(d * rng.uniform(0.5, 1.0)), 0.0, 0.0]]})
    else:  # teach
        phases.append(_strokes_phase(rng, "teaching", vmax=1.15, record=True))
        phases.append(_hold("pause", rng.uniform(0.1, 0.5)))
        phases.append({"kind": "playback", "label": "execution", "program": "taught"})
    phases.append(_hold("rest", 0.2))
    text = _toml(rid, kind, "no_trip", SHIPPED, start, phases, note=f"seed {seed}")
    return Run(rid, seed, "nominal", kind, "", 0.0, SHIPPED, text)


# ----------------------------------------------------------------- violating

VIOLATION_KINDS = ("tcp_speed", "joint_velocity", "joint_acceleration", "min_distance",
                   "approach_velocity", "estop")


def _prefix(rng, vmax=1.1):
    """Random nominal activity before the violation, ending at rest."""
    phases = [_hold("at rest", rng.uniform(0.05, 1.0))]
    if rng.random() < 0.6:
        phases.append(_strokes_phase(rng, "nominal strokes", vmax=vmax, amax=1.3,
                                     legs=_stroke_legs(rng, rng.randint(1, 2), (0.1, 0.5), 0.1) + [[0.0, 0.0, 0.0]]))
        phases.append(_hold("settle", rng.uniform(0.3, 0.8)))
    return phases


def violating(index: int, attempt: int, base_seed: str) -> Run:
    seed = f"{base_seed}:violating:{index}:{attempt}"
    rng = random.Random(seed)
    kind = VIOLATION_KINDS[index % len(VIOLATION_KINDS)]  # an even mix, in a fixed rotation
    rid = f"violating:{index}"
    cell_path = STRICT if kind == "approach_velocity" else SHIPPED
    cell = avlib.load_cell_cached(cell_path)
    margin = rng.uniform(0.05, {"approach_velocity": 0.15, "tcp_speed": 0.25}.get(kind, 0.40))
    start = _start_near_home(rng, 0.7)
    phases = _prefix(rng)
    braking = _hold("braking", 0.7)
    if kind == "tcp_speed":
        # As sim/scenarios/tcp_overspeed.toml: to one side, then a sweep across
        # (straight lines in y far out would leave the arm's reach).
        v = cell.tcp_max * (1 + margin)
        side = 1.0 if rng.random() < 0.5 else -1.0
        y0 = side * rng.uniform(0.35, 0.5)
        phases.append({"kind": "strokes", "label": "to one side", "speed_m_s": _r(rng.uniform(0.4, 0.9), 3),
                       "path_accel_m_s2": 1.2, "waypoints_m": [[0.0, _r(y0), 0.0]]})
        acc = rng.uniform(2.2, 2.8)
        ln = min(1.35, v * v / acc + 0.3)  # long enough to get to speed (the handle lags)
        phases.append({"kind": "strokes", "label": "the fast sweep", "speed_m_s": _r(v, 4),
                       "path_accel_m_s2": _r(acc, 3),
                       "waypoints_m": [[0.0, _r(-side * ln), _r(rng.uniform(-0.1, 0.1))]]})
    elif kind in ("joint_velocity", "joint_acceleration"):
        k = rng.randrange(6)
        base = [(0, 30, -5, -45, -30, 0), (0, 10, 0, 0, 30, 0), (0, 30, -5, -150, 0, 0)][rng.randrange(3)]
        start = [_r(base[j] + rng.uniform(-8, 8), 3) for j in range(6)]
        phases = [_hold("at rest", rng.uniform(0.05, 2.0))]
        sign = 1.0 if rng.random() < 0.5 else -1.0
        if kind == "joint_velocity":
            v = cell.qdot_ub[k] * (1 + margin)
            a = cell.qddot_ub[k] * (rng.uniform(0.3, 0.7) if k < 3 else rng.uniform(0.5, 0.85))
        else:
            a = cell.qddot_ub[k] * (1 + margin)
            v = cell.qdot_ub[k] * rng.uniform(0.7, 0.9)
        # Room to move: up to the bound, then braking (2 qddot_max); the joint
        # starts further back when its range needs it.
        travel = cell.qdot_ub[k] ** 2 / (2 * min(a, cell.qddot_ub[k])) * 1.2 + \
            cell.qdot_ub[k] ** 2 / (4 * cell.qddot_max[k]) + 0.05
        lo, hi = cell.q_min[k] + 0.05, cell.q_max[k] - 0.05
        qs = math.radians(start[k])
        if sign > 0 and qs + travel > hi:
            qs = max(lo, hi - travel)
        if sign < 0 and qs - travel < lo:
            qs = min(hi, lo + travel)
        start[k] = _r(D(qs), 3)
        if kind == "joint_velocity":
            jerk = D(a) * rng.uniform(5, 25)
        else:
            # A step, or a ramp of at least 0.75 rad/s^2 a cycle (11,000 deg/s^3 at 4 ms):
            # the two channels form q'' differently (A: second difference of the
            # positions, +-0.125 rad/s^2 of quantisation, half a cycle behind; B and
            # the simulator: difference of the drive velocities, +-0.25 rad/s^2), so
            # on a gentler ramp channel A can see the crossing a cycle before the
            # sample does (a margin of 5 % puts every sample beyond the bound: the
            # velocity quantum is 1 mrad/s against 10.8 to 31.4 mrad/s a cycle).
            jerk = 0.0 if rng.random() < 0.5 else rng.uniform(12000, 40000)
        sp, ac, je = [0.0] * 6, [0.0] * 6, [0.0] * 6
        sp[k], ac[k], je[k] = _r(sign * D(v)), _r(D(a)), _r(jerk)
        ramp_s = v / a + (a / math.radians(jerk) if jerk else 0.0) + 0.6
        phases.append({"kind": "joint_profile", "label": f"joint {k + 1} past its bound",
                       "duration_s": _r(ramp_s, 3), "speed_deg_s": sp, "accel_deg_s2": ac,
                       "jerk_deg_s3": je})
    elif kind == "min_distance":
        # From the shipped start, 0.455 m is reached about 0.635 m back along -x
        # (sim/scenarios/min_distance.toml); the distance then falls about 0.98 m/m.
        back = 0.68 + cell.min_distance * margin / 0.98 + rng.uniform(0.05, 0.15)
        start = [_r(avlib.HOME_Q_DEG[j] + rng.uniform(-3, 3), 3) for j in range(6)]
        start[0] = _r(rng.uniform(-40, 40), 3)
        phases.append({"kind": "strokes", "label": "pulled back towards the body",
                       "speed_m_s": _r(rng.uniform(0.1, 0.5), 3),
                       "path_accel_m_s2": _r(rng.uniform(0.5, 1.5), 3),
                       "waypoints_m": [[_r(-back), _r(rng.uniform(-0.1, 0.1)), _r(rng.uniform(-0.1, 0.1))]]})
    elif kind == "approach_velocity":
        # sim/scenarios/approach_velocity.toml: the elbow approaches at about
        # 0.85 m/rad x the joint 2 rate while joint 3 turns back as fast.
        start = [_r(rng.uniform(-60, 60), 3), _r(-10 + rng.uniform(-4, 4), 3), _r(10 + rng.uniform(-4, 4), 3),
                 _r(rng.uniform(-10, 10), 3), _r(20 + rng.uniform(-8, 8), 3), _r(rng.uniform(-90, 90), 3)]
        phases = [_hold("at rest", rng.uniform(0.05, 2.5))]
        w = cell.max_rel_velocity * (1 + margin) / 0.85
        a = math.radians(rng.uniform(50, 110))
        jerk = D(a) * rng.uniform(5, 15)
        phases.append({"kind": "joint_profile", "label": "the elbow swings at the operator",
                       "duration_s": _r(w / a + a / math.radians(jerk) + 0.6, 3),
                       "speed_deg_s": [0, _r(D(w)), _r(-D(w)), 0, 0, 0],
                       "accel_deg_s2": [0, _r(D(a)), _r(D(a)), 0, 0, 0],
                       "jerk_deg_s3": [0, _r(jerk), _r(jerk), 0, 0, 0]})
    else:  # estop
        margin = 0.0
        s = _strokes_phase(rng, "a stroke, cut short", vmax=1.2)
        s["duration_s"] = _r(rng.uniform(0.1, 1.5), 3)
        phases.append(s)
        phases.append({"kind": "hold", "label": "e-stop pressed", "duration_s": 0.5, "estop": "pressed"})
    phases.append(braking)
    text = _toml(rid, kind, "trip", cell_path, start, phases, check=kind,
                 note=f"margin {margin:.3f}, seed {seed}")
    return Run(rid, seed, "violating", kind, kind, margin, cell_path, text)
