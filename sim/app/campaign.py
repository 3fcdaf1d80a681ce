"""`quadsitl campaign`: Monte Carlo over seeded variations of missions, in parallel processes. I/O shell.

A seed's variation (`vary`, pure) flips the sign of each obstacle's velocity with probability 1/2, draws
velocity_scale from {0.05, 0.1, 0.2}, jitters the spawn by up to +-1 m North and East and scales the
target's speed by a factor in [0.8, 1.2]. The same seed gives the same variation for every APF variant,
so the fields are compared on identical worlds; `quadsitl simulate MISSION --seed N` re-flies one.
"""

from __future__ import annotations

import dataclasses
import math
import os
import random
import sys
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from fc.contracts.mission_file import Mission, MotionSpec
from sim.app.simulate import load_checked, simulate

VELOCITY_SCALES = (0.05, 0.1, 0.2)


def _neg(v: Any) -> Any:
    return None if v is None else tuple(-x for x in v)


def _scale_speed(m: MotionSpec, k: float) -> MotionSpec:
    if m.type == "linear" and m.velocity is not None:
        return dataclasses.replace(m, velocity=tuple(k * x for x in m.velocity))
    if m.type == "waypoints" and m.speed is not None:
        return dataclasses.replace(m, speed=k * m.speed)
    if m.type == "circle" and m.angular_speed is not None:
        return dataclasses.replace(m, angular_speed=k * m.angular_speed)
    return m


def vary(mission: Mission, seed: int) -> tuple[Mission, dict[str, Any]]:
    """The seed's variation of `mission` (NED) and a description of what was drawn."""
    rng = random.Random(f"{mission.name}:{seed}")
    flips = [rng.random() < 0.5 for _ in mission.obstacles.items]
    scale = rng.choice(VELOCITY_SCALES)
    dn, de = rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)
    k_target = rng.uniform(0.8, 1.2)
    items = []
    for it, flip in zip(mission.obstacles.items, flips):
        if flip:
            it = dataclasses.replace(it, velocity=_neg(it.velocity),
                                     motion=None if it.motion is None else dataclasses.replace(
                                         it.motion, velocity=_neg(it.motion.velocity),
                                         angular_speed=None if it.motion.angular_speed is None
                                         else -it.motion.angular_speed))
        items.append(it)
    sp = mission.vehicle.spawn
    out = dataclasses.replace(
        mission,
        vehicle=dataclasses.replace(mission.vehicle, spawn=(sp[0] + dn, sp[1] + de, sp[2])),
        target=dataclasses.replace(mission.target, motion=_scale_speed(mission.target.motion, k_target)),
        obstacles=dataclasses.replace(mission.obstacles, items=tuple(items), velocity_scale=scale),
    )
    desc = {"seed": seed, "flips": [it.id for it, f in zip(mission.obstacles.items, flips) if f],
            "velocity_scale": scale, "spawn_offset_ne_m": [dn, de], "target_speed_factor": k_target}
    return out, desc


def _run_one(path: str, seed: int, controller: str | None, variant: str,
             estimator: str | None = None) -> dict[str, Any]:
    mission, desc = vary(load_checked(path), seed)
    res = simulate(mission, controller=controller, apf_variant=variant, estimator=estimator, sensor_seed=seed)
    res["variation"] = desc
    res["seed"] = seed
    return res


def percentiles(xs: Sequence[float]) -> dict[str, float | None]:
    """p5 / p50 / p95 (linear interpolation) and the minimum; None when empty."""
    s = sorted(xs)
    if not s:
        return {"p5": None, "p50": None, "p95": None, "min": None}

    def q(p: float) -> float:
        x = p * (len(s) - 1)
        lo = math.floor(x)
        hi = min(lo + 1, len(s) - 1)
        return s[lo] + (s[hi] - s[lo]) * (x - lo)

    return {"p5": q(0.05), "p50": q(0.5), "p95": q(0.95), "min": s[0]}


def summarise(mission: str, controller: str, variant: str, runs: list[dict[str, Any]],
              worst_n: int = 5) -> dict[str, Any]:
    """One campaign element: success rate, percentiles, worst seeds (lowest clearance first among failures)."""
    runs = sorted(runs, key=lambda r: r["seed"])
    ok = [r for r in runs if r["success"]]
    clear = [r["min_clearance_m"] for r in runs if r["min_clearance_m"] is not None]
    cap = [r["capture_time_s"] for r in runs if r["capture_time_s"] is not None]
    worst = sorted(runs, key=lambda r: (r["success"], r["min_clearance_m"] if r["min_clearance_m"] is not None
                                        else math.inf))[:worst_n]
    return {
        "mission": mission,
        "controller": controller,
        "apf_variant": variant,
        "seeds": len(runs),
        "success_rate": len(ok) / len(runs) if runs else 0.0,
        "collision_rate": sum(r["collided"] for r in runs) / len(runs) if runs else 0.0,
        "min_clearance_m": percentiles(clear),
        "capture_time_s": percentiles(cap),
        "worst_seeds": [{k: r[k] for k in ("seed", "success", "collided", "min_clearance_m", "capture_time_s",
                                           "follow_max_m")} | {"variation": r["variation"]} for r in worst],
        "runs": runs,
    }


def run_campaign(paths: Sequence[str], seeds: int, jobs: int | None = None, controller: str | None = None,
                 variants: Sequence[str] = ("dynamic",), progress: bool = True,
                 estimator: str | None = None) -> list[dict[str, Any]]:
    """Every (mission, variant, seed) in a process pool; one summary per (mission, variant). The seed also seeds
    the sensor noise the estimator flies on (`estimator`: None = the fc config's, ekf)."""
    missions = {p: load_checked(p) for p in paths}  # fail fast on a bad file
    tasks = [(p, s, controller, v, estimator) for p in paths for v in variants for s in range(seeds)]
    jobs = jobs or os.cpu_count() or 1
    results: dict[tuple[str, str], list[dict[str, Any]]] = {(p, v): [] for p in paths for v in variants}
    done = 0
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futs = {pool.submit(_run_one, *t): t for t in tasks}
        for fut in as_completed(futs):
            p, _, _, v, _ = futs[fut]
            results[(p, v)].append(fut.result())
            done += 1
            if progress:
                width = 30
                fill = round(width * done / len(tasks))
                sys.stderr.write(f"\r[{'#' * fill}{'.' * (width - fill)}] {done}/{len(tasks)} runs")
                sys.stderr.flush()
    if progress:
        sys.stderr.write("\n")
    out = []
    for (p, v), runs in results.items():
        ctrl = controller or missions[p].controller
        out.append(summarise(missions[p].name, ctrl, v, runs))
    return out


def format_campaign(summaries: list[dict[str, Any]]) -> str:
    """A readable table of campaign summaries."""
    def f(x: Any) -> str:
        return "-" if x is None else f"{x:.2f}"

    head = (f"{'mission':<20}{'apf':<9}{'seeds':>6}{'success':>9}{'collide':>9}"
            f"{'clear p5':>10}{'p50':>7}{'min':>7}{'capture p50':>13}{'p95':>7}   worst seeds")
    lines = [head, "-" * len(head)]
    for s in summaries:
        c, t = s["min_clearance_m"], s["capture_time_s"]
        worst = ", ".join(f"{w['seed']}{'' if w['success'] else '!'}" for w in s["worst_seeds"])
        lines.append(f"{s['mission']:<20}{s['apf_variant']:<9}{s['seeds']:>6}{100 * s['success_rate']:>8.1f}%"
                     f"{100 * s['collision_rate']:>8.1f}%{f(c['p5']):>10}{f(c['p50']):>7}{f(c['min']):>7}"
                     f"{f(t['p50']):>13}{f(t['p95']):>7}   {worst}")
    lines.append("(! = failed; re-fly one with: quadsitl simulate MISSION --seed N --apf-variant V)")
    return "\n".join(lines)
