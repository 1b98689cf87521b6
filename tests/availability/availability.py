#!/usr/bin/env python3
"""Availability evidence: the PLC does not trip when nothing
is wrong, and never fails to trip when something is.

  1. walk     24 simulated hours (default 86400 s; 21.6 million cycles at 4 ms)
              of nominal walk-through on the shipped cell in virtual time, as
              runs of one hour (--walk-run) each from its own power-up, --jobs
              at a time, each at its own raster speeds: no trip; the wall time
              is reported;
  2. random   randomized runs in virtual time, seeded and reproducible: nominal
              runs (no false trip) and violating runs (no missed trip);
  3. vcan     a nominal walk-through of 600 s in real time on vcan against both
              PLC channel processes (scripts/with-vcan scripts/demo-vcan, cell
              re-timed to a 20 ms cycle): no trip; late cycles counted.

The truth is the simulator's own (sim --truth): the first check that failed in
its own kinematics and geometry on the samples as sent, before the PLC first
took torque away. Per run:
  false trip    the PLC tripped while every check had passed up to its trip cycle
  missed trip   a check failed and the PLC did not trip
  late trip     a check failed and the PLC tripped, but not on that cycle
A nominal run is one whose truth passed on every cycle with every check at most
ENVELOPE (0.97) of its bound (the generators aim at up to about 0.95); a
candidate outside that is drawn again (the next attempt of its index), and is
kept in the tally as a rejected candidate: "truth failed" ones must have
tripped on the cycle of the failure; "borderline" ones (truth passed, some check
above the envelope) are reported with what the PLC did, and a trip there is
listed with its seed but does not fail the campaign. A violating run is one
whose truth failed; a candidate whose violation never happened is drawn again
likewise (it must not have tripped).

Usage (from the repository root):
  tests/availability/availability.py [--build build] [--out out] [--seed S]
      [--walk S] [--walk-run S] [--nominal N] [--violating N] [--vcan S|0] [--jobs 2]
      [--report FILE] [--short] [--keep DIR]
  tests/availability/availability.py --show RUN_ID [--seed S]   e.g. violating:17
      (prints the scenario of that run, to be run with build/bin/sim --fast --truth)
--short: 60 s walk-through (one run), 50 + 50 randomized runs, no vcan (make test).
--hour S is the old name of --walk S.
Exit status 0 when there is no false, missed or late trip and nothing failed
to run; 1 otherwise; 2 on bad usage.
"""
from __future__ import annotations

import argparse
import collections
import concurrent.futures as cf
import csv
import json
import math
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.dont_write_bytecode = True
import avlib  # noqa: E402
import randomized  # noqa: E402

SHIPPED = "config/ga_ol.toml"
ENVELOPE = 0.97
DEFAULT_SEED = "availability"
MAX_ATTEMPTS = 12
TIMING_CAUSES = {"peer_missing", "handle_missing", "inputs", "discrepancy", "signature"}


def log(msg=""):
    print(msg, flush=True)


def ratios(o: avlib.Outcome, cell: avlib.Cell) -> dict:
    """Each check's worst value on the truth's cycles, as a share of its bound."""
    return {
        "tcp_speed": o.truth_tcp / cell.tcp_max,
        "joint_velocity": o.peak_jvel,
        "joint_acceleration": o.peak_jacc,
        "min_distance": cell.min_distance / o.truth_dmin if o.truth_dmin > 0 else math.inf,
        "approach_velocity": o.truth_approach / cell.max_rel_velocity,
    }


# ----------------------------------------------------------------- part 1: the long walk-through

# Part 1 is a series of runs of at most --walk-run seconds (the simulator runs
# no scenario longer than 4000 s), each from its own power-up, at most --jobs
# at a time. The first walks the block at FIRST_WALK_SPEEDS; every other one
# at its own speeds (horizontal raster, vertical raster, diagonal strokes,
# m/s), drawn from the seed, so that no two
# runs simulate the same hour (virtual time is deterministic).
FIRST_WALK_SPEEDS = (1.2, 1.0, 1.0)
WALK_SPEED_RANGE = (0.8, 1.2)  # m/s; the TCP bound is 1.30


def walk_speeds(seed: str, index: int):
    if index == 0:
        return FIRST_WALK_SPEEDS
    rng = random.Random(f"{seed}:walk:{index}")
    return tuple(round(rng.uniform(*WALK_SPEED_RANGE), 2) for _ in range(3))


def _walk_part(args, tmp, cell, index, seconds):
    speeds = walk_speeds(args.seed, index)
    name = f"walkthrough_{int(seconds)}s_part{index + 1}"
    text, blocks, block_s = avlib.walkthrough_for(args.sim, cell, SHIPPED, tmp, seconds, name,
                                                  speeds=speeds)
    path = os.path.join(tmp, name + ".toml")
    with open(path, "w") as f:
        f.write(text)
    keep = os.path.join(args.keep, name + ".toml")
    shutil.copyfile(path, keep)
    t0 = time.monotonic()
    o = avlib.run_sim(args.sim, path)
    wall = time.monotonic() - t0
    c = avlib.classify(o)
    ok = o.ok and c == "correct_no_trip"
    return {
        "part": index + 1, "speeds": speeds, "blocks": blocks, "block_s": block_s,
        "scenario": keep, "simulated_s": o.cycles * cell.period_ms * 1e-3, "cycles": o.cycles,
        "wall_s": wall, "trips": int(o.tripped), "class": c,
        "truth": o.truth_check or "every check passed",
        "peak_tcp": o.truth_tcp, "min_distance": o.truth_dmin, "max_approach": o.truth_approach,
        "peak_jvel": o.peak_jvel, "peak_jvel_joint": o.peak_jvel_joint,
        "peak_jacc": o.peak_jacc, "peak_jacc_joint": o.peak_jacc_joint,
        "ratios": ratios(o, cell) if o.ok else {}, "summary": o.summary or o.error,
        "truth_line": o.truth_line, "ok": ok}


def part_walk(args, tmp, results):
    """args.walk simulated seconds as runs of at most args.walk_run seconds, in parallel."""
    cell = avlib.load_cell(SHIPPED)
    n = max(1, math.ceil(args.walk / args.walk_run - 1e-9))
    each = args.walk / n
    log(f"  {n} run(s) of {each:.0f} s each, {min(n, args.jobs)} at a time (rasters at "
        f"{WALK_SPEED_RANGE[0]} to {FIRST_WALK_SPEEDS[0]} m/s, the gun pulled back to about "
        f"0.50 m from the body and out again, playback)")
    t0 = time.monotonic()
    parts = []
    with cf.ThreadPoolExecutor(max_workers=max(1, min(n, args.jobs))) as pool:
        futures = [pool.submit(_walk_part, args, tmp, cell, i, each) for i in range(n)]
        for fut in cf.as_completed(futures):
            p = fut.result()
            parts.append(p)
            log(f"  run {p['part']} of {n} (speeds {p['speeds']} m/s, {p['blocks']} blocks of "
                f"{p['block_s']:.1f} s, {p['scenario']}): {p['summary']}")
            log(f"    {p['truth_line']}")
            log(f"    {p['simulated_s']:.1f} s simulated, {p['cycles']} cycles in "
                f"{p['wall_s']:.1f} s wall; trips {p['trips']}: "
                f"{'PASS' if p['ok'] else 'FAIL (' + p['class'] + ')'}")
    parts.sort(key=lambda p: p["part"])
    wall = time.monotonic() - t0
    ok = all(p["ok"] for p in parts)
    trips = sum(p["trips"] for p in parts)
    sim_s = sum(p["simulated_s"] for p in parts)
    cycles = sum(p["cycles"] for p in parts)
    host = f"{os.cpu_count()} CPUs, {_cpu_model()}"
    results["walkthrough"] = {
        "simulated_s": sim_s, "cycles": cycles, "wall_s": wall, "trips": trips,
        "false_trips": sum(p["trips"] for p in parts if p["class"] == "false_trip"),
        "parts": parts, "host": host, "ok": ok}
    log(f"  -> {sim_s:.1f} s ({sim_s / 3600.0:.2f} h) simulated, {cycles} cycles in {wall:.1f} s "
        f"wall ({host}); trips {trips}: {'PASS' if ok else 'FAIL'}")
    return ok


def _cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


# ----------------------------------------------------------------- part 2: randomized

def _one(args, tmp, run: randomized.Run):
    path = os.path.join(tmp, run.run_id.replace(":", "_") + f"_{run.seed.rsplit(':', 1)[1]}.toml")
    with open(path, "w") as f:
        f.write(run.text)
    o = avlib.run_sim(args.sim, path, timeout=120)
    os.unlink(path)
    return o


def _record(run, attempt, o, status):
    cell = avlib.load_cell_cached(run.cell)
    r = ratios(o, cell) if o.ok else {}
    return {"run": run.run_id, "attempt": attempt, "seed": run.seed, "family": run.family,
            "kind": run.kind, "intended": run.intended, "margin": round(run.margin, 4),
            "cell": run.cell, "status": status, "class": avlib.classify(o),
            "truth": o.truth_check, "truth_cycle": o.truth_cycle, "truth_value": o.truth_value,
            "truth_bound": o.truth_bound, "tripped": o.tripped, "trip_check": o.trip_check,
            "trip_cycle": o.trip_cycle, "stop_s": o.stop_s, "cycles": o.cycles, "sim_verdict": o.verdict,
            "why": o.why, "error": o.error,
            **{f"r_{k}": (round(v, 5) if math.isfinite(v) else v) for k, v in r.items()}}


def nominal_task(args, tmp, index):
    """Draw attempts for one nominal index until one is a nominal run."""
    rows = []
    for attempt in range(MAX_ATTEMPTS):
        run = randomized.nominal(index, attempt, args.seed)
        o = _one(args, tmp, run)
        if not o.ok:
            rows.append(_record(run, attempt, o, "error"))
            break
        r = ratios(o, avlib.load_cell_cached(run.cell))
        if o.truth_check:
            rows.append(_record(run, attempt, o, "rejected: truth failed"))
        elif max(r.values()) > ENVELOPE:
            rows.append(_record(run, attempt, o, "rejected: borderline"))
        else:
            rows.append(_record(run, attempt, o, "nominal"))
            break
    return rows


def violating_task(args, tmp, index):
    rows = []
    for attempt in range(MAX_ATTEMPTS):
        run = randomized.violating(index, attempt, args.seed)
        o = _one(args, tmp, run)
        if not o.ok:
            rows.append(_record(run, attempt, o, "error"))
            break
        if not o.truth_check:
            rows.append(_record(run, attempt, o, "rejected: no violation"))
        else:
            rows.append(_record(run, attempt, o, "violating"))
            break
    return rows


def part_random(args, tmp, results):
    t0 = time.monotonic()
    rows = []
    with cf.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futs = [pool.submit(nominal_task, args, tmp, i) for i in range(args.nominal)]
        futs += [pool.submit(violating_task, args, tmp, i) for i in range(args.violating)]
        done = 0
        for fut in cf.as_completed(futs):
            rows.extend(fut.result())
            done += 1
            if done % 250 == 0:
                log(f"  ... {done}/{len(futs)} runs ({time.monotonic() - t0:.0f} s)")
    wall = time.monotonic() - t0
    key = lambda r: (r["family"], int(r["run"].split(":")[1]), r["attempt"])  # noqa: E731
    rows.sort(key=key)
    with open(os.path.join(args.out, "availability_runs.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()) if rows else ["run"])
        w.writeheader()
        w.writerows(rows)

    nom = [r for r in rows if r["status"] == "nominal"]
    vio = [r for r in rows if r["status"] == "violating"]
    rej_truth = [r for r in rows if r["status"] == "rejected: truth failed"]
    rej_border = [r for r in rows if r["status"] == "rejected: borderline"]
    rej_noviol = [r for r in rows if r["status"] == "rejected: no violation"]
    errors = [r for r in rows if r["status"] == "error" or r["class"] == "error"]
    false_nom = [r for r in nom if r["class"] != "correct_no_trip"]
    missed = [r for r in rows if r["class"] == "missed_trip"]
    late = [r for r in rows if r["class"] == "late_trip"]
    false_truth = [r for r in rej_truth + vio if r["class"] in ("false_trip", "no_release")]
    false_noviol = [r for r in rej_noviol if r["class"] != "correct_no_trip"]
    border_trips = [r for r in rej_border if r["tripped"]]
    unfilled_n = args.nominal - len({r["run"] for r in nom})
    unfilled_v = args.violating - len({r["run"] for r in vio})
    envelope_max = {k: max((r[f"r_{k}"] for r in nom), default=math.nan)
                    for k in ("tcp_speed", "joint_velocity", "joint_acceleration", "min_distance",
                              "approach_velocity")}
    matrix = collections.Counter((r["intended"], r["truth"]) for r in vio)
    stops = [r["stop_s"] for r in vio if r["tripped"] and math.isfinite(r["stop_s"])]
    stop_max = max(stops, default=math.nan)
    stop_over = sum(1 for x in stops if x > 0.35)
    ok = not (false_nom or missed or late or false_truth or false_noviol or errors
              or unfilled_n or unfilled_v)
    results["random"] = {
        "seed": args.seed, "wall_s": wall, "sim_runs": len(rows), "nominal": len(nom),
        "violating": len(vio), "false_trips_nominal": len(false_nom),
        "missed_trips": len(missed), "late_trips": len(late),
        "rejected_truth_failed": len(rej_truth), "rejected_borderline": len(rej_border),
        "borderline_trips": len(border_trips), "rejected_no_violation": len(rej_noviol),
        "false_trips_other": len(false_truth) + len(false_noviol), "errors": len(errors),
        "unfilled": unfilled_n + unfilled_v, "envelope_max": envelope_max,
        "nominal_kinds": dict(collections.Counter(r["kind"] for r in nom)),
        "matrix": {f"{a} -> {b}": n for (a, b), n in sorted(matrix.items())},
        "rejected_truth_classes": dict(collections.Counter(r["class"] for r in rej_truth)),
        "rejected_truth_checks": dict(collections.Counter(r["truth"] for r in rej_truth)),
        "stop_max_s": stop_max, "stop_over_0_35": stop_over, "stops": len(stops),
        "vio_cycles_total": sum(r["cycles"] for r in vio),
        "nom_cycles_total": sum(r["cycles"] for r in nom),
        "problems": [{k: r[k] for k in ("run", "attempt", "seed", "kind", "status", "class", "truth",
                                         "trip_check", "truth_cycle", "trip_cycle", "error")}
                     for r in false_nom + missed + late + false_truth + false_noviol + errors],
        "borderline": [{k: r[k] for k in ("run", "attempt", "seed", "kind", "class", "tripped")}
                       | {"worst": max(("tcp_speed", "joint_velocity", "joint_acceleration",
                                        "min_distance", "approach_velocity"),
                                       key=lambda k: r[f"r_{k}"])}
                       | {"worst_ratio": max(r[f"r_{k}"] for k in envelope_max)}
                       for r in rej_border],
        "ok": ok}
    log(f"  {len(rows)} simulator runs in {wall:.1f} s wall ({args.jobs} in parallel), seed '{args.seed}'")
    log(f"  nominal runs   {len(nom):5d}: false trips {len(false_nom)}")
    log(f"  violating runs {len(vio):5d}: missed trips {len(missed)}, late trips {len(late)}, "
        f"false trips {len(false_truth)}")
    log(f"  rejected candidates: {len(rej_truth)} truth failed ({dict(collections.Counter(r['class'] for r in rej_truth))}), "
        f"{len(rej_border)} borderline ({len(border_trips)} tripped), {len(rej_noviol)} without violation "
        f"({len(false_noviol)} tripped)")
    for r in results["random"]["problems"]:
        log(f"  PROBLEM: {r}")
    log(f"  -> {'PASS' if ok else 'FAIL'}")
    return ok


# ----------------------------------------------------------------- part 3: vcan

def retime(src, ms, dst):
    """As scripts/demo-vcan: the cell's [cycle] at MS ms (SCT 2.5 T, SRVT T/2, discrepancy 5 T)."""
    text = open(src).read()
    for key, val in (("period_ms", ms), ("sct_ms", ms * 5 // 2), ("srvt_ms", max(1, ms // 2)),
                     ("discrepancy_ms", ms * 5)):
        text = re.sub(rf"(?m)^{key} *=.*$", f"{key} = {val}", text)
    with open(dst, "w") as f:
        f.write(text)


def read_events(path):
    ev = []
    try:
        with open(path) as f:
            for line in f:
                try:
                    ev.append(json.loads(line))
                except json.JSONDecodeError:
                    pass
    except OSError:
        pass
    return ev


LOGLINE = re.compile(r"^\((\d+\.\d+)\) \S+ ([0-9A-Fa-f]+)#([0-9A-Fa-f]*)")


def bus_timing(path, period_ms):
    """From the simulator's field-bus log: how regularly it released its cycles
    (gaps between handle frames) and how long the PLC took to answer each cycle
    (from the cycle's last encoder frame to the later of its two STO halves)."""
    gaps, lat = [], []
    last_handle = None
    sent = {}  # counter -> time of the cycle's last encoder frame
    sto = {}  # counter -> [time A, time B]
    try:
        f = open(path)
    except OSError:
        return {}
    with f:
        for line in f:
            m = LOGLINE.match(line)
            if not m:
                continue
            t, cid, data = float(m.group(1)), int(m.group(2), 16), bytes.fromhex(m.group(3))
            if cid == 0x10F and len(data) == 4:
                if last_handle is not None:
                    gaps.append((t - last_handle) * 1e3)
                last_handle = t
            elif cid == 0x10E and len(data) >= 1:
                counter = data[-2] ^ 0xFF if len(data) == 8 else None
                if counter is not None:
                    sent[counter] = t
                    sto[counter] = [None, None]
            elif cid in (0x101, 0x102) and len(data) == 4:
                counter = data[2] if cid == 0x101 else data[2] ^ 0xFF
                if counter in sto and sto[counter][cid - 0x101] is None:
                    sto[counter][cid - 0x101] = t
                    if None not in sto[counter]:
                        lat.append((max(sto[counter]) - sent[counter]) * 1e3)
                        del sto[counter]
    if not gaps:
        return {}
    lat.sort()
    return {"cycle_gap_max_ms": max(gaps), "cycle_gaps_over_1_5T": sum(1 for g in gaps if g > 1.5 * period_ms),
            "answer_max_ms": lat[-1] if lat else math.nan,
            "answer_p99_ms": lat[int(0.99 * (len(lat) - 1))] if lat else math.nan,
            "answers_over_peer_wait": sum(1 for x in lat if x > 0.75 * period_ms), "answers": len(lat)}


def part_vcan(args, tmp, results):
    period = 20
    cell20 = os.path.join(tmp, f"ga_ol_{period}ms.toml")
    retime(SHIPPED, period, cell20)
    cell = avlib.load_cell(cell20)
    name = f"walkthrough_{int(args.vcan)}s"
    text, blocks, block_s = avlib.walkthrough_for(args.sim, cell, cell20, tmp, args.vcan, name)
    text = text.replace(f'cell = "{cell20}"', f'cell = "{SHIPPED}"')
    outdir = os.path.join(args.out, "availability", "vcan")
    os.makedirs(outdir, exist_ok=True)
    scen = os.path.join(args.keep, name + "_vcan.toml")
    with open(scen, "w") as f:
        f.write(text)
    # The same scenario in virtual time on the re-timed cell first: it must be nominal there.
    pre = avlib.run_sim(args.sim, scen, config=cell20)
    log(f"  virtual time, {period} ms cell: {pre.summary or pre.error}")
    log(f"  {pre.truth_line}")
    pre_ok = pre.ok and avlib.classify(pre) == "correct_no_trip"
    attempts = []
    timeout = int(args.vcan + 300)
    # The guest is one host process (with helpers) that other work on the host
    # can stall for longer than a peer verdict may wait. AVAILABILITY_VCAN_SCHED:
    #   nice (default)  the guest at nice -10 when permitted;
    #   fifo            the guest at SCHED_FIFO 1 on the host (chrt; root): it then
    #                   preempts ordinary work on the host while it runs (the
    #                   kernel's RT throttling still leaves the others 5 %);
    #   none            as the caller.
    mode = os.environ.get("AVAILABILITY_VCAN_SCHED", "nice")
    nice = {"nice": ["nice", "-n", "-10"], "fifo": ["chrt", "-f", "1"]}.get(mode, [])
    if nice:
        probe = subprocess.run(nice + ["true"], capture_output=True, text=True)
        if probe.returncode != 0 or probe.stderr:
            nice = []  # not permitted here
    sched = " ".join(nice) if nice else "as the caller"
    log(f"  guest scheduling: {sched}")
    for f in os.listdir(outdir):  # what an earlier campaign left
        if f.startswith(name + "_vcan"):
            os.unlink(os.path.join(outdir, f))
    for attempt in range(1 + args.vcan_retries):
        # demo-vcan names its files after the scenario file: one per attempt.
        base = f"{name}_vcan{attempt + 1}"
        scen_a = os.path.join(tmp, base + ".toml")
        shutil.copyfile(scen, scen_a)
        log(f"  real time on vcan (scripts/with-vcan scripts/demo-vcan, {period} ms, "
            f"WITH_VCAN_TIMEOUT={timeout}): {blocks} blocks of {block_s:.1f} s ...")
        env = dict(os.environ, WITH_VCAN_TIMEOUT=str(timeout))
        t0 = time.monotonic()
        p = subprocess.run(nice + ["scripts/with-vcan", "scripts/demo-vcan", args.build, outdir,
                                   str(period), scen_a], capture_output=True, text=True, env=env)
        wall = time.monotonic() - t0
        txt = os.path.join(outdir, base + ".txt")
        out_text = open(txt).read() if os.path.exists(txt) else ""
        o = avlib.parse(out_text)
        ev = {ch: read_events(os.path.join(outdir, f"{base}.{ch}.jsonl")) for ch in "ab"}
        trips = [(ch, e.get("check"), e.get("cycle")) for ch in "ab" for e in ev[ch]
                 if e.get("event") in ("trip", "fault")]
        late_verdicts = sum(1 for ch in "ab" for e in ev[ch]
                            if e.get("event") == "link" and e.get("check") == "peer_verdict_missing")
        rejected = sum(1 for ch in "ab" for e in ev[ch] if e.get("event") == "rejected")
        sim_s = o.cycles * period * 1e-3
        timing = bus_timing(os.path.join(outdir, base + ".log"), period)
        a = {"attempt": attempt + 1, "timing": timing, "rc": p.returncode, "wall_s": wall, "summary": o.summary,
             "cycles": o.cycles, "simulated_s": sim_s, "late_cycles": o.late,
             "tripped": o.tripped, "trip_check": o.trip_check, "trip_time": o.trip_time,
             "plc_trips": trips, "late_peer_verdicts": late_verdicts, "rejected_frames": rejected,
             "peak_tcp": o.peak_tcp, "min_distance": o.min_distance, "max_approach": o.max_approach,
             "stderr": (p.stdout + p.stderr).strip()[-600:] if not o.summary else ""}
        attempts.append(a)
        log(f"  attempt {attempt + 1}: {o.summary or 'no summary: ' + a['stderr']}")
        log(f"    {sim_s:.1f} s real time in {wall:.0f} s wall; timer releases late: {o.late}; "
            f"PLC trips: {trips or 'none'}; peer verdicts late at a channel: {late_verdicts}")
        if timing:
            log(f"    bus: longest gap between cycles {timing['cycle_gap_max_ms']:.1f} ms "
                f"({timing['cycle_gaps_over_1_5T']} over 1.5 T); answer (last encoder frame to "
                f"both STO halves) p99 {timing['answer_p99_ms']:.1f} ms, max {timing['answer_max_ms']:.1f} ms, "
                f"{timing['answers_over_peer_wait']} over the peer wait of {0.75 * period:.0f} ms")
        clean = bool(o.summary) and o.released and not o.tripped and not trips
        if clean:
            break
        timing_trip = trips and all(c in TIMING_CAUSES for _, c, _ in trips)
        if not timing_trip or attempt == args.vcan_retries:
            break
        log("  [ RETRY ] the trip was for a late verdict or input (host load stalls the "
            "user-mode-linux guest), not a check: once more")
    last = attempts[-1]
    ok = pre_ok and bool(last["summary"]) and not last["tripped"] and not last["plc_trips"]
    results["vcan"] = {"scenario": scen, "period_ms": period, "virtual_summary": pre.summary,
                       "sched": sched,
                       "virtual_truth": pre.truth_line, "attempts": attempts, "outdir": outdir,
                       "ok": ok}
    log(f"  -> {'PASS' if ok else 'FAIL'}")
    return ok


# ----------------------------------------------------------------- the report

def fmt(x, n=3):
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{n}f}"


def report(args, results, total_wall):
    L = ["# Availability evidence", "",
         f"Generated by `tests/availability/availability.py` (`make availability`); seed "
         f"`{args.seed}`; build `{args.build}`; total wall time {total_wall:.0f} s.", "",
         "Truth = the simulator's own checks (its kinematics and geometry, on the samples as "
         "sent; `sim --truth`). False trip: the PLC tripped while every check had passed up to "
         "its trip cycle. Missed trip: a check failed and the PLC did not trip. Late trip: it "
         "tripped, but not on the cycle of the first failure.", ""]
    h = results.get("walkthrough")
    if h:
        L += [f"## 1. {h['simulated_s']:.0f} s ({h['simulated_s'] / 3600.0:.2f} h) of nominal walk-through "
              f"in virtual time (shipped cell, 4 ms)", "",
              f"{len(h['parts'])} run(s), each from its own power-up, {args.jobs} at a time; wall time {h['wall_s']:.1f} s on {h['host']}.", "",
              "| run | block speeds | simulated | cycles | wall | trips | truth | peak TCP | min distance | max approach | peak joint velocity | peak joint acceleration | result |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for p in h["parts"]:
            L.append(
              f"| {p['part']} | {', '.join(f'{x:g}' for x in p['speeds'])} m/s | {p['simulated_s']:.1f} s | {p['cycles']} "
              f"| {p['wall_s']:.1f} s | {p['trips']} | {p['truth']} "
              f"| {fmt(p['peak_tcp'])} m/s | {fmt(p['min_distance'])} m | {fmt(p['max_approach'])} m/s "
              f"| {fmt(p['peak_jvel'])} (joint {p['peak_jvel_joint']}) | {fmt(p['peak_jacc'])} (joint {p['peak_jacc_joint']}) "
              f"| {'PASS' if p['ok'] else 'FAIL'} |")
        L += [f"| all | | {h['simulated_s']:.1f} s | {h['cycles']} | {h['wall_s']:.1f} s | {h['trips']} "
              f"(false: {h['false_trips']}) | | | | | | | {'PASS' if h['ok'] else 'FAIL'} |", "",
              "Bounds: TCP 1.30 m/s, distance >= 0.455 m, approach 1.30 m/s; joint ratios are of "
              "each joint's eq. (1)/(2) bound. Block speeds: horizontal raster, vertical raster, "
              "diagonal strokes. Scenarios: "
              + (f"`{h['parts'][0]['scenario']}`" if len(h["parts"]) == 1 else
                 f"`{h['parts'][0]['scenario']}` to `{os.path.basename(h['parts'][-1]['scenario'])}`")
              + ".", ""]
    r = results.get("random")
    if r:
        em = r["envelope_max"]
        L += ["## 2. Randomized runs (virtual time)", "",
              f"{r['sim_runs']} simulator runs in {r['wall_s']:.1f} s wall ({args.jobs} in parallel).", "",
              "| runs | count | false trips | missed trips | late trips |", "|---|---|---|---|---|",
              f"| nominal (truth passed, every check <= {ENVELOPE} of its bound) | {r['nominal']} | {r['false_trips_nominal']} | - | - |",
              f"| violating (truth failed) | {r['violating']} | {r['false_trips_other']} | {r['missed_trips']} | {r['late_trips']} |",
              f"| rejected nominal candidates: truth failed | {r['rejected_truth_failed']} | (in the row above) | (in missed/late) | |",
              f"| rejected nominal candidates: borderline (truth passed, a check above {ENVELOPE}) | {r['rejected_borderline']} | {r['borderline_trips']} (reported, not counted) | - | - |",
              f"| rejected violating candidates: no violation happened | {r['rejected_no_violation']} | (in the row above) | - | - |",
              "", f"Nominal kinds: {r['nominal_kinds']}; {r['nom_cycles_total']} cycles. Highest share of "
              f"its bound reached by each check in the nominal runs: TCP speed {fmt(em['tcp_speed'])}, "
              f"joint velocity {fmt(em['joint_velocity'])}, joint acceleration {fmt(em['joint_acceleration'])}, "
              f"distance (bound / distance) {fmt(em['min_distance'])}, approach {fmt(em['approach_velocity'])}.", "",
              "Violating runs, intended violation -> first check the truth saw fail (the PLC must trip "
              "for that one, on that cycle):", ""]
        L += [f"- {k}: {n}" for k, n in r["matrix"].items()]
        L += ["", f"Trip to standstill in the violating runs (the simulator's brakes): at most "
              f"{fmt(r['stop_max_s'])} s over {r['stops']} trips; above stop_time_s = 0.35 s: "
              f"{r['stop_over_0_35']}."]
        L += ["", f"Rejected nominal candidates whose truth failed, by check: {r['rejected_truth_checks']}; "
              f"by outcome: {r['rejected_truth_classes']}.", ""]
        if r["borderline"]:
            trips = [b for b in r["borderline"] if b["tripped"]]
            L += [f"Borderline candidates: {len(r['borderline'])}, of which {len(trips)} tripped:", ""]
            for b in trips[:40]:
                L.append(f"- `{b['run']}` attempt {b['attempt']} (seed `{b['seed']}`, {b['kind']}): "
                         f"{b['worst']} at {b['worst_ratio']:.4f} of its bound in the truth, PLC {b['class']}")
            L.append("")
        if r["problems"]:
            L += ["Problems:", ""] + [f"- {p}" for p in r["problems"]] + [""]
        L += [f"Every run: `{os.path.join(args.out, 'availability_runs.csv')}`. To see one: "
              "`tests/availability/availability.py --show RUN_ID --attempt N > x.toml; "
              "build/bin/sim --fast --truth --scenario x.toml`.", ""]
    v = results.get("vcan")
    if v:
        L += ["## 3. Real time on vcan (both PLC processes, 20 ms cycle, user-mode-linux guest)", "",
              f"Virtual time on the same cell first: {v['virtual_summary']}", "",
              f"Guest scheduling on the host: `{v['sched']}`. A trip for a late peer verdict or input (host "
              "load stalling the guest), not a check, is run once more, visibly.", "",
              "| attempt | real time | wall | trips | PLC trip events | timer releases late | peer verdicts late | longest cycle gap | PLC answer p99 / max | peak TCP | min distance | max approach |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for a in v["attempts"]:
            trip = f"1 ({a['trip_check']} at {a['trip_time']:.2f} s)" if a["tripped"] else "0"
            L.append(f"| {a['attempt']} | {a['simulated_s']:.1f} s ({a['cycles']} cycles) | {a['wall_s']:.0f} s "
                     f"| {trip} "
                     f"| {a['plc_trips'] or 'none'} | {a['late_cycles']} | {a['late_peer_verdicts']} "
                     f"| {fmt(a['timing'].get('cycle_gap_max_ms'), 1)} ms "
                     f"| {fmt(a['timing'].get('answer_p99_ms'), 1)} / {fmt(a['timing'].get('answer_max_ms'), 1)} ms "
                     f"| {fmt(a['peak_tcp'])} m/s | {fmt(a['min_distance'])} m | {fmt(a['max_approach'])} m/s |")
        L += ["", f"Logs: `{v['outdir']}`. Result: {'PASS' if v['ok'] else 'FAIL'}.", ""]
    verdict = all(x["ok"] for x in results.values())
    L += [f"**availability: {'PASS' if verdict else 'FAIL'}**", ""]
    return "\n".join(L), verdict


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--out", default="out")
    ap.add_argument("--seed", default=DEFAULT_SEED)
    ap.add_argument("--walk", "--hour", dest="walk", type=float, default=86400.0,
                    help="simulated seconds of part 1's walk-through, all runs together (0: skip)")
    ap.add_argument("--walk-run", type=float, default=3600.0,
                    help="part 1's runs last at most this long, each from its own power-up "
                         "(the simulator's limit: 4000 s)")
    ap.add_argument("--nominal", type=int, default=1000)
    ap.add_argument("--violating", type=int, default=1000)
    ap.add_argument("--vcan", type=float, default=600.0, help="real-time seconds on vcan (0: skip)")
    ap.add_argument("--vcan-retries", type=int, default=int(os.environ.get("AVAILABILITY_VCAN_RETRIES", "1")))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--report", default=None, help="default OUT/availability.md")
    ap.add_argument("--keep", default=None, help="where the generated long scenarios go "
                    "(default OUT/availability)")
    ap.add_argument("--short", action="store_true", help="60 s, 50 + 50 runs, no vcan")
    ap.add_argument("--show", default=None, metavar="RUN_ID")
    ap.add_argument("--attempt", type=int, default=0)
    args = ap.parse_args()
    if args.show:
        fam, _, idx = args.show.partition(":")
        if fam not in ("nominal", "violating") or not idx.isdigit():
            ap.error("--show nominal:N or violating:N")
        run = (randomized.nominal(int(idx), args.attempt, args.seed) if fam == "nominal"
               else randomized.violating(int(idx), args.attempt, args.seed))
        sys.stdout.write(run.text)
        return 0
    if args.short:
        args.walk, args.nominal, args.violating, args.vcan = 60.0, 50, 50, 0.0
    if not os.path.isfile(SHIPPED):
        ap.error("run from the repository root")
    args.sim = os.path.join(args.build, "bin", "sim")
    if not os.access(args.sim, os.X_OK):
        log(f"availability: {args.sim} not found (make all)")
        return 1
    os.makedirs(args.out, exist_ok=True)
    args.keep = args.keep or os.path.join(args.out, "availability")
    os.makedirs(args.keep, exist_ok=True)
    report_path = args.report or os.path.join(args.out, "availability.md")
    results = {}
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="availability.") as tmp:
        if args.walk > 0:
            log(f"== 1. {args.walk:.0f} s ({args.walk / 3600.0:.2f} h) of nominal walk-through in "
                "virtual time (shipped cell, 4 ms) ==")
            part_walk(args, tmp, results)
        if args.nominal + args.violating > 0:
            log(f"== 2. {args.nominal} nominal and {args.violating} violating randomized runs in virtual time ==")
            part_random(args, tmp, results)
        if args.vcan > 0:
            log(f"== 3. {args.vcan:.0f} s of nominal walk-through in real time on vcan ==")
            part_vcan(args, tmp, results)
    text, verdict = report(args, results, time.monotonic() - t0)
    with open(report_path, "w") as f:
        f.write(text)
    with open(os.path.splitext(report_path)[0] + ".json", "w") as f:
        json.dump(results, f, indent=1, default=str)
    log("")
    log(text)
    log(f"report: {report_path}")
    for name, res in results.items():
        log(f"check: {name}: {'PASS' if res['ok'] else 'FAIL'}")
    return 0 if verdict else 1


if __name__ == "__main__":
    sys.exit(main())
