"""`quadsitl report`: the paper's figures (PNG) and tables (one Markdown file) reproduced in process. I/O shell.

Deterministic. By default the figures and tables fly on the truth (the paper's full state feedback) and the
same scenarios and missions fly again on the onboard EKF (the sim's seeded sensors), whose rows and estimate
errors go beside truth's (`ESTIMATORS_DEFAULT`); what it runs and writes is in the README's report section.
"""

from __future__ import annotations

import logging
import math
import os
import shutil
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np

from fc.contracts.names import CONTROLLERS, ESTIMATORS
from fc.contracts.schema import ConfigError
from gcs.track import Track, closest_approach, moving_obstacles, ned_to_enu

log = logging.getLogger("quadsitl.report")

LABEL = {"st_smc": "ST-SMC", "nt_st_smc": "NT-ST-SMC"}
SCENARIO_KEYS = ("S1", "S2", "S3", "S2:ideal", "S3:ideal")
DEFAULT_SCENARIOS = SCENARIO_KEYS
FIGURE_SCENARIO = "S3"
MISSIONS_DIR = Path(__file__).resolve().parents[2] / "missions"
DEFAULT_MISSIONS = tuple(str(MISSIONS_DIR / f"paper-m{k}.yaml") for k in range(1, 5))
DEFAULT_OUT = Path("runs") / "report"
# What the report flies on: the first estimator flies the figures and the tables (`scenarios`, `missions`), each
# other one the same scenarios and missions again, its rows beside the first's (`beside`)
ESTIMATORS_DEFAULT = ("truth", "ekf")
EST_LABEL = {"truth": "truth", "ekf": "EKF"}
RECORD_EVERY = 10  # mission track rows kept for the pictures: every 10th control step (50 Hz)
WINDOW_S = 10.0  # the time axis of the surface, command and attitude figures (the t_conv window)

# The paper's captions of Figs 1-12, verbatim.
PAPER_CAPTIONS = {
    1: "The sliding surface of the quadrotor position using ST-SMC",
    2: "The sliding surface of the quadrotor attitude using ST-SMC",
    3: "Quadrotor control commands using the ST-SMC",
    4: "Quadrotor control commands using the ST-SMC",
    5: "The attitude of the quadrotor using the ST-SMC",
    6: "The position of the quadrotor using the ST-SMC in 3D",
    7: "The sliding surface of the quadrotor position using nonsingular terminal ST-SMC",
    8: "The sliding surface of the quadrotor attitude using nonsingular terminal ST-SMC",
    9: "Quadrotor control commands using the nonsingular terminal ST-SMC",
    10: "Quadrotor control commands using the nonsingular terminal ST-SMC",
    11: "The attitude of the quadrotor using the nonsingular terminal ST-SMC",
    12: "The position of the quadrotor in 3D using the nonsingular terminal ST-SMC",
}
# (figure number, file stem, what is drawn) for each controller's scenario figures: ST Figs 1-6, NT Figs 7-12.
_SCENARIO_FIGS: dict[str, list[tuple[int, str, str]]] = {
    ctrl: [(base + 1, "position_surfaces", "position sliding variables s_x, s_y, s_z"),
           (base + 2, "attitude_surfaces", "attitude sliding variables s_roll, s_pitch, s_yaw"),
           (base + 3, "thrust_U1", "collective thrust U1"),
           (base + 4, "torques_U2_U4", "torques U2, U3, U4"),
           (base + 5, "attitude", "roll, pitch, yaw and their commands"),
           (base + 6, "position_3d", "3-D position and reference")]
    for ctrl, base in (("st_smc", 0), ("nt_st_smc", 6))
}

_REACH_CAPTION = "Obstacle avoidance with dynamic obstacles and moving target when the quadrotor reaches the target"
_WITH_TARGET_CAPTION = "Crossing the obstacles and moving the quadrotor with the target"
_PATH_CAPTIONS = ("The path of the quadrotor through obstacles in two dimensions",
                  "The path of the quadrotor through obstacles in three dimensions")
# The paper's mission figures (2-D, 3-D) and what it reports for each mission (control.md 5, [P] section 4).
PAPER_MISSIONS: dict[str, dict[str, Any]] = {
    "paper-m1": {"figures": (14, 15), "captions": ("Obstacle avoidance with static obstacles and fixed target",
                                                   "Obstacle avoidance with static obstacles and fixed target in 3D"),
                 "paper": "reaches the target at (20, 43) (Figs 14-15)"},
    "paper-m2": {"figures": (16, 17), "captions": ("Obstacle avoidance with static obstacles and moving target",
                                                   "Obstacle avoidance with static obstacles and moving target in 3D"),
                 "paper": "reaches the target at (10, 43), moves with it to (5, 43) (Figs 16-17)"},
    "paper-m3": {"figures": (22, 23), "captions": _PATH_CAPTIONS,
                 "paper": "capture at (36, 43), end at (27, 43) (Figs 18-23)",
                 "snapshots": (
                     (18, "start", "Obstacle avoidance with dynamic obstacles and moving target at the beginning "
                                   "of the mission",
                      "the initial positions: the quadrotor at (-10, -20), the target at (45, 43)"),
                     (19, "crossing", "Obstacle avoidance with dynamic obstacles and moving target while crossing "
                                      "obstacles",
                      "the quadrotor after passing the obstacles, the target moved to (38, 43)"),
                     (20, "capture", _REACH_CAPTION,
                      "the moment of reaching the target: the target and the quadrotor at (36, 43)"),
                     (21, "end", _WITH_TARGET_CAPTION,
                      "the quadrotor moving with the target at the end of the flight, both at (27, 43)"))},
    "paper-m4": {"figures": (27, 28), "captions": _PATH_CAPTIONS,
                 "paper": "capture at (35, 43) (Fig 25) or (30, 43) (Fig 27), end at (25, 43) (Figs 24-28)",
                 "snapshots": (
                     (24, "crossing", "Obstacle avoidance with dynamic and static obstacles and moving target "
                                      "while crossing obstacles",
                      "the quadrotor crossing obstacles at (10, 0), the target at (40, 43) (its text says "
                      "\"Figure 23\")"),
                     (25, "capture", _REACH_CAPTION,
                      "the moment of reaching the target: the quadrotor and the target at (35, 43)"),
                     (26, "end", _WITH_TARGET_CAPTION,
                      "crossing the obstacles and moving with the target (the text gives no point; the target "
                      "ends at (25, 43))"))},
}
# What each snapshot moment is, in our run (snapshot_moments).
MOMENTS = {
    "start": "the mission start (takeoff height reached)",
    "crossing": "the tightest pass of a moving obstacle before capture (the argmin of its surface distance)",
    "capture": "the capture (the result's capture_time_s)",
    "end": "the end of the mission",
}
_MOMENT_TITLES = {"start": "mission start", "crossing": "tightest pass of a moving obstacle", "capture": "capture",
                  "end": "end of the mission"}


def parse_scenario_key(key: str) -> tuple[str, str]:
    """'S3' -> ('S3', 'physical'), 'S3:ideal' -> ('S3', 'ideal'); ConfigError for anything else."""
    if key not in SCENARIO_KEYS:
        raise ConfigError(f"--scenarios: unknown scenario {key!r} (choose from {', '.join(SCENARIO_KEYS)})")
    name, _, inner = key.partition(":")
    return name, inner or "physical"


def check_out_dir(out: Path) -> Path:
    """The output folder, created if missing; ConfigError if it cannot be one."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out: {out} exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out: cannot create {out}: {exc.strerror or exc}") from None
    if not os.access(out, os.W_OK):
        raise ConfigError(f"--out: {out} is not writable")
    return out


# ---- figures (matplotlib imported lazily: the `plot` extra) -------------------------------------------------

def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _time_plot(path: Path, t: Any, series: Sequence[tuple[str, Any, str]], ylabel: str, title: str,
               refs: Sequence[tuple[str, Any, str]] = ()) -> Path:
    """One axis of time series (label, values, colour), optional dashed references; first WINDOW_S seconds."""
    plt = _pyplot()
    m = t <= WINDOW_S
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for label, y, colour in series:
        ax.plot(t[m], y[m], color=colour, lw=1.2, label=label)
    for label, y, colour in refs:
        ax.plot(t[m], y[m], color=colour, lw=0.9, ls="--", label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(True, lw=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path


def _position_3d(path: Path, tr: Any, title: str) -> Path:
    plt = _pyplot()
    p = np.array([ned_to_enu(x) for x in tr.p])
    pd = np.array([ned_to_enu(x) for x in tr.p_d])
    fig = plt.figure(figsize=(8, 6.5))
    ax: Any = fig.add_subplot(projection="3d")
    ax.plot(pd[:, 0], pd[:, 1], pd[:, 2], "g--", lw=1.2, label="reference p_d")
    ax.plot(p[:, 0], p[:, 1], p[:, 2], "r-", lw=1.2, label="vehicle p")
    ax.plot([p[0, 0]], [p[0, 1]], [p[0, 2]], "ro", ms=4)
    ax.set_xlabel("East [m]")
    ax.set_ylabel("North [m]")
    ax.set_zlabel("Up [m]")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper left", fontsize=8)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path


def scenario_figures(out: Path, tr: Any, controller: str, run_label: str) -> list[dict[str, Any]]:
    """The six figures of one controller's figure run (Figs 1-6 for ST-SMC, 7-12 for NT-ST-SMC)."""
    figs = []
    t = tr.t
    colours = ("tab:red", "tab:green", "tab:blue", "tab:purple")
    for num, stem, what in _SCENARIO_FIGS[controller]:
        path = out / f"fig{num:02d}_{controller}_{stem}.png"
        title = f"Fig {num} (ours): {what}, {LABEL[controller]}, {run_label}"
        if stem == "position_surfaces":
            series = [(f"s_{c} ({n})", tr.s[:, i], colours[i])
                      for i, (c, n) in enumerate((("x", "North"), ("y", "East"), ("z", "Down")))]
            _time_plot(path, t, series, f"s [{_SURFACE_UNITS[controller][0]}, NED]", title)
        elif stem == "attitude_surfaces":
            series = [(f"s_{a}", tr.s[:, 3 + i], colours[i]) for i, a in enumerate(("roll", "pitch", "yaw"))]
            _time_plot(path, t, series, f"s [{_SURFACE_UNITS[controller][1]}, FRD]", title)
        elif stem == "thrust_U1":
            _time_plot(path, t, [("U1 thrust", tr.u[:, 0], colours[0])], "U1 [N]", title)
        elif stem == "torques_U2_U4":
            series = [(f"U{i + 2} ({a})", tr.u[:, i + 1], colours[i]) for i, a in enumerate(("roll", "pitch", "yaw"))]
            _time_plot(path, t, series, "torque [N m, FRD]", title)
        elif stem == "attitude":
            series = [(a, tr.eta[:, i], colours[i]) for i, a in enumerate(("roll", "pitch", "yaw"))]
            refs = [(f"{a} command", tr.eta_cmd[:, i], colours[i]) for i, a in enumerate(("roll", "pitch", "yaw"))]
            _time_plot(path, t, series, "angle [rad, FRD]", title, refs)
        else:
            _position_3d(path, tr, title)
        figs.append({"figure": num, "file": path.name, "caption": PAPER_CAPTIONS[num],
                     "ours": f"{what}, {LABEL[controller]}, {run_label}"})
    return figs


# Sliding-variable units (control.md 2): ST s = e_dot + lam e is a rate; NT s = e + sig(e_dot)^gamma / lam is not
_SURFACE_UNITS = {"st_smc": ("m/s", "rad/s"), "nt_st_smc": ("m", "rad")}


def snapshot_moments(track: Track, capture_time_s: float | None,
                     kinds: Sequence[str] = tuple(MOMENTS)) -> dict[str, tuple[int, str | None]]:
    """The track sample of each snapshot moment (MOMENTS) and the obstacle it is about, if any.

    start = the first sample, end = the last, capture = the first sample at or after capture_time_s;
    crossing = the argmin, over the moving obstacles (all of them when none moves) and the samples up to the
    capture (the whole track without one), of the obstacle's surface distance to the vehicle's centre. A
    moment that does not exist (no capture, no obstacle, an empty track) is left out.
    """
    n = len(track.t_s)
    k_cap = None
    if capture_time_s is not None:
        k_cap = next((k for k, t in enumerate(track.t_s) if t >= capture_time_s - 1e-9), None)
    found: dict[str, tuple[int, str | None]] = {}
    for kind in kinds if n else ():
        if kind == "start":
            found[kind] = (0, None)
        elif kind == "end":
            found[kind] = (n - 1, None)
        elif kind == "capture" and k_cap is not None:
            found[kind] = (k_cap, None)
        elif kind == "crossing":
            closest = closest_approach(track, None if k_cap is None else k_cap + 1)
            moving = moving_obstacles(track) or set(closest)
            passes = [(d, k, oid) for oid, (k, _c, _r, d) in closest.items() if oid in moving]
            if passes:
                _d, k, oid = min(passes)
                found[kind] = (k, oid)
    return found


def closest_table(track: Track, vehicle_radius_m: float) -> list[dict[str, Any]]:
    """Each obstacle's closest approach over the whole track: when, the clearance (surface distance minus the
    vehicle radius), where the vehicle and the target were (East, North), whether the obstacle moves."""
    moving = moving_obstacles(track)
    return [{"id": oid, "moving": oid in moving, "t_s": track.t_s[k], "clearance_m": d - vehicle_radius_m,
             "vehicle_enu": list(ned_to_enu(track.vehicle[k])[:2]), "target_enu": list(ned_to_enu(track.target[k])[:2])}
            for oid, (k, _c, _r, d) in closest_approach(track).items()]


def _snapshot_figures(out: Path, track: Track, mission: Any, capture_time_s: float | None) -> list[dict[str, Any]]:
    """The paper's snapshot figures of the mission (PAPER_MISSIONS "snapshots"), one PNG per moment found."""
    from gcs.plots import plot_snapshot

    specs = PAPER_MISSIONS.get(mission.name, {}).get("snapshots", ())
    moments = snapshot_moments(track, capture_time_s, [kind for _n, kind, _c, _s in specs])
    ctrl = LABEL.get(mission.controller, mission.controller)
    moving = moving_obstacles(track)
    figs = []
    for num, kind, caption, shows in specs:
        if kind not in moments:
            log.warning("%s: no %s moment, Fig %d not drawn", mission.name, kind, num)
            continue
        k, oid = moments[kind]
        t = track.t_s[k]
        veh, tgt = ned_to_enu(track.vehicle[k]), ned_to_enu(track.target[k])
        what, short = MOMENTS[kind], _MOMENT_TITLES[kind]
        if oid is not None and oid not in moving:  # snapshot_moments fell back to the static obstacles
            what, short = (x.replace("a moving obstacle", "an obstacle (none moves)") for x in (what, short))
        if oid is not None:
            d = next(math.dist(track.vehicle[k], c) - r for i, c, r in track.obstacles[k] if i == oid)
            passed = f": {oid}, clearance {d - mission.vehicle.radius_m:.2f} m"
            what, short = what + passed, short + passed
        name = f"fig{num:02d}_{mission.name}_t{t:.1f}s.png"
        plot_snapshot(out / name, track, k, f"Fig {num} (ours): {mission.name}, {ctrl}, t = {t:.1f} s\n{short}",
                      highlight=oid)
        figs.append({"figure": num, "file": name, "caption": caption, "moment": kind, "t_s": t, "obstacle": oid,
                     "ours": f"{mission.name}, {ctrl}, top-down at t = {t:.1f} s, {what}; the vehicle at "
                             f"({veh[0]:.1f}, {veh[1]:.1f}), the target at ({tgt[0]:.1f}, {tgt[1]:.1f})",
                     "paper_shows": shows})
    return figs


def mission_figures(out: Path, track: Track, mission: Any,
                    capture_time_s: float | None = None) -> list[dict[str, Any]]:
    """The mission's top-down and 3-D pictures (gcs.plots), named after the paper's figure numbers, and for
    the moving-obstacle missions the snapshots at the moments of snapshot_moments (capture at capture_time_s)."""
    if not track.t_s:  # the mission clock never started (e.g. the takeoff timed out): nothing to draw
        log.warning("%s: no mission track, no pictures", mission.name)
        return []
    from gcs.plots import plot_flight

    paper = PAPER_MISSIONS.get(mission.name)
    tmp = out / f".plots-{mission.name}-{os.getpid()}"
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        written = plot_flight(tmp, track, mission)
        figs = []
        for k, (src, view) in enumerate(zip(written, ("top_down", "3d"), strict=True)):
            if paper is not None:
                num = paper["figures"][k]
                name = f"fig{num:02d}_{mission.name}_{view}.png"
                caption = paper["captions"][k]
            else:
                num, name, caption = None, f"mission_{mission.name}_{view}.png", f"{mission.name} ({view})"
            src.replace(out / name)
            figs.append({"figure": num, "file": name, "caption": caption,
                         "ours": f"{mission.name}, {LABEL.get(mission.controller, mission.controller)}, "
                                 f"{'top-down (East/North)' if k == 0 else '3-D (East/North/Up)'}"})
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return figs + _snapshot_figures(out, track, mission, capture_time_s)


# ---- the jobs (top-level functions: they run in worker processes) -------------------------------------------

def scenario_job(key: str, controller: str, out: str | None, profile: str = "paper",
                 estimator: str = "truth") -> dict[str, Any]:
    """Fly one scenario with one controller; its metrics, and with `out` the figures of that run."""
    from sim.app.scenarios import metrics, run, scenario

    name, inner = parse_scenario_key(key)
    sc = scenario(name)
    t0 = time.perf_counter()
    rigs: list[Any] = []
    tr = run(sc, controller, inner, profile, estimator=estimator, rig_out=rigs)
    res: dict[str, Any] = {"key": key, "controller": controller, "estimator": estimator, "metrics": metrics(sc, tr),
                           "estimate_error": rigs[0].error.result(), "figures": []}
    if out is not None:
        res["figures"] = scenario_figures(Path(out), tr, controller, f"{name} ({inner} inner loop)")
    log.debug("%s %s: %.1f s", key, controller, time.perf_counter() - t0)
    return res


def _track(record: list[dict[str, Any]], ids: Sequence[str], every: int = RECORD_EVERY) -> Track:
    tr = Track()
    for row in record[::every]:
        if row["target"] is None:
            continue
        tr.t_s.append(row["t"])
        tr.vehicle.append(tuple(row["p"]))
        tr.target.append(tuple(row["target"]))
        tr.obstacles.append([(oid, tuple(c), r) for oid, (c, r) in zip(ids, row["obstacles"], strict=True)])
    return tr


def capture_point_enu(record: list[dict[str, Any]], capture_time_s: float | None) -> list[float] | None:
    """Where the target was (East, North; the paper's (x, y)) when it was captured."""
    if capture_time_s is None:
        return None
    for row in record:
        if row["t"] >= capture_time_s - 1e-9 and row["target"] is not None:
            e, n, _u = ned_to_enu(row["target"])
            return [e, n]
    return None


def mission_job(path: str, controller: str, out: str | None, estimator: str = "truth") -> dict[str, Any]:
    """Fly one mission with one controller; its result, the capture point and, with `out`, its pictures."""
    from sim.app.simulate import load_checked, simulate

    mission = load_checked(path)
    record: list[dict[str, Any]] = []
    res = simulate(mission, controller=controller, record=record, estimator=estimator)
    row: dict[str, Any] = {"path": path, "mission": mission.name, "controller": controller, "estimator": estimator,
                           "result": res,
                           "capture_point_enu": capture_point_enu(record, res["capture_time_s"]), "figures": [],
                           "closest_approach": None}
    if out is not None:
        import dataclasses

        flown = dataclasses.replace(mission, controller=controller)
        track = _track(record, [it.id for it in mission.obstacles.items])
        row["figures"] = mission_figures(Path(out), track, flown, res["capture_time_s"])
        row["closest_approach"] = closest_table(track, mission.vehicle.radius_m)
    log.debug("%s %s: %.1f s", mission.name, controller, res["wall_time_s"])
    return row


def run_jobs(tasks: Sequence[tuple[Callable[..., Any], tuple[Any, ...]]], jobs: int) -> list[Any]:
    """Every task, in a process pool of `jobs` workers when jobs > 1; results in task order. The campaign's progress
    display (sim.app.progress: a bar on a terminal, a periodic line otherwise), in the parent."""
    from sim.app.progress import Progress

    n = len(tasks)
    bar = Progress(n, "report", log, every_s=0.0)  # a line per run: they are long
    try:
        if jobs <= 1 or n <= 1:
            out = []
            for fn, a in tasks:
                out.append(fn(*a))
                bar.update()
            return out
        with ProcessPoolExecutor(max_workers=min(jobs, n)) as pool:
            futs = {pool.submit(fn, *a): i for i, (fn, a) in enumerate(tasks)}
            for _ in as_completed(futs):
                bar.update()
            return [f.result() for f in sorted(futs, key=futs.__getitem__)]
    finally:
        bar.close()


# ---- assembling the results --------------------------------------------------------------------------------

def assemble_compare(key: str, ms: dict[str, dict[str, Any]], profile: str = "paper", estimator: str = "truth",
                     errors: dict[str, dict[str, float]] | None = None) -> dict[str, Any]:
    """The compare JSON object (sim.app.scenarios.compare) of scenario key `key` from the two controllers' metrics
    and estimate errors (zeros when not given)."""
    from sim.app.scenarios import compare_result

    name, inner = parse_scenario_key(key)
    return compare_result(name, inner, profile, ms, estimator, errors)


def _f(v: Any, unit: str = "", digits: int = 3) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if not math.isfinite(v):
            return str(v)
        return f"{v:.{digits}g}{unit}"
    return f"{v}{unit}"


def _paper(group: str, key: str | None, controller: str) -> str:
    from sim.app.scenarios import PAPER

    p = PAPER[controller].get(group)
    if isinstance(p, dict):
        return _f(p.get(key)) if key in p else "-"
    return "-" if p is None else str(p)


def _table(head: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return [*out, ""]


def scenario_tables(cmp: dict[str, Any], other: dict[str, Any] | None = None) -> list[str]:
    """Markdown tables of one scenario: surfaces, attitude, tracking and chattering, paper beside ours; with
    `other` (the same scenario's compare object on another estimator, the EKF) its columns beside ours and its
    estimate errors."""
    st, nt, ratio = cmp["controllers"]["st_smc"], cmp["controllers"]["nt_st_smc"], cmp["nt_over_st"]
    if other is not None:
        ost, ont, oratio = other["controllers"]["st_smc"], other["controllers"]["nt_st_smc"], other["nt_over_st"]
        lab = EST_LABEL.get(other["estimator"], other["estimator"])
    lines = ["Sliding variables, t_conv [s] (paper: ST Figs 1-2, NT Figs 7-8 text and Table 3 reaching times):", ""]
    rows = []
    for ch in ("x", "y", "z", "roll", "pitch", "yaw"):
        g = "surface_convergence_s"
        rows.append([f"s_{ch}", _paper(g, ch, "st_smc"), _f(st[g][ch]), _paper(g, ch, "nt_st_smc"),
                     _paper("reaching_time_table3_s", ch, "nt_st_smc"), _f(nt[g][ch]), _f(ratio[g][ch])]
                    + ([_f(ost[g][ch]), _f(ont[g][ch])] if other is not None else []))
    head = ["channel", "paper ST", "ours ST", "paper NT", "paper NT Table 3", "ours NT", "NT/ST"]
    lines += _table(head + ([f"{lab} ST", f"{lab} NT"] if other is not None else []), rows)
    lines += ["Attitude error: t_conv [s] and overshoot [%] (paper: ST Fig 5, NT Fig 11):", ""]
    rows = []
    for a in ("roll", "pitch", "yaw"):
        g, o = "attitude_convergence_s", "overshoot_pct"
        rows.append([a, _paper(g, a, "st_smc"), _f(st[g][a]), _paper(g, a, "nt_st_smc"), _f(nt[g][a]),
                     _f(ratio[g][a]), _paper(o, a, "st_smc"), _f(st[o][a]), _f(nt[o][a])]
                    + ([_f(ost[g][a]), _f(ont[g][a]), _f(ost[o][a]), _f(ont[o][a])] if other is not None else []))
    head = ["angle", "paper ST t_conv", "ours ST", "paper NT t_conv", "ours NT", "NT/ST", "paper ST overshoot",
            "ours ST", "ours NT"]
    lines += _table(head + ([f"{lab} ST t_conv", f"{lab} NT t_conv", f"{lab} ST overshoot", f"{lab} NT overshoot"]
                            if other is not None else []), rows)
    lines += ["Tracking, disturbance and chattering (the paper's claims are qualitative: Figs 3-4, 6, 9-10, 12 "
              "and the text):", ""]
    specs: list[tuple[str, Callable[[dict[str, Any]], Any], str]] = [
        ("position RMS [m]", lambda m: m["position_rms_m"], "tracks the reference path well (Figs 6, 12)"),
        ("disturbance peak 10-15 s [m]", lambda m: m["disturbance_peak_m"], "NT: smaller disturbance effect (text)"),
        ("RMS after 20 s [m]", lambda m: m["post_disturbance_rms_m"], "NT: smaller disturbance effect (text)"),
    ]
    for u in ("U1", "U2", "U3", "U4"):
        unit = "N/s" if u == "U1" else "N m/s"
        specs.append((f"total variation {u} [{unit}]", lambda m, u=u: m["control_tv_per_s"][u],
                      "no chattering (Figs 3-4, 9-10)"))
    rows = []
    for label, get, paper in specs:
        beside = [_f(get(ost)), _f(get(ont)), _f(get(oratio))] if other is not None else []
        rows.append([label, _f(get(st)), _f(get(nt)), _f(get(ratio)), *beside, paper])
    pct = [f"{100 * st['saturated_fraction']:.2f} %", f"{100 * nt['saturated_fraction']:.2f} %",
           _f(ratio["saturated_fraction"])]
    if other is not None:
        pct += [f"{100 * ost['saturated_fraction']:.2f} %", f"{100 * ont['saturated_fraction']:.2f} %",
                _f(oratio["saturated_fraction"])]
    rows.append(["saturated control steps", *pct, "-"])
    head = ["metric", "ours ST", "ours NT", "NT/ST"]
    lines += _table(head + ([f"{lab} ST", f"{lab} NT", f"{lab} NT/ST"] if other is not None else []) + ["paper"],
                    rows)
    if other is not None:
        lines += [f"Estimate error of the {lab} runs (the estimate against the truth over the run):", ""]
        lines += _table(ERROR_HEAD, [error_row(LABEL[c], other["estimate_error"][c]) for c in CONTROLLERS])
    return lines


ERROR_HEAD = ("run", "position RMS", "position max", "velocity RMS", "attitude RMS")


def error_row(run: str, err: dict[str, float]) -> list[str]:
    """One row of an estimate-error table (fc.contracts.estimate_error's result)."""
    return [run, _f(err["pos_rms_m"], " m"), _f(err["pos_max_m"], " m"), _f(err["vel_rms_m_s"], " m/s"),
            _f(err["att_rms_deg"], " deg")]


def _geomean(xs: Sequence[float | None]) -> tuple[float | None, int]:
    """Geometric mean of the positive values, and how many were left out (None, or a ratio of 0)."""
    v = [x for x in xs if x is not None and x > 0.0]
    return (math.exp(sum(math.log(x) for x in v) / len(v)) if v else None), len(xs) - len(v)


def observations(scenarios: dict[str, dict[str, Any]]) -> list[str]:
    """Data-driven bullets: where our numbers agree with the paper's claims and where they do not."""
    out = []
    for key, cmp in scenarios.items():
        st, nt, r = cmp["controllers"]["st_smc"], cmp["controllers"]["nt_st_smc"], cmp["nt_over_st"]
        s_st = [v for v in st["surface_convergence_s"].values() if v is not None]
        slow = [ch for ch, v in st["surface_convergence_s"].items() if v is not None and v >= 0.8]
        verdict = "holds" if not slow else f"does not hold for {', '.join('s_' + c for c in slow)}"
        g, left_out = _geomean(list(r["surface_convergence_s"].values()) + list(r["attitude_convergence_s"].values()))
        excluded = f", {left_out} left out (undefined, or 0 where NT converged at once)" if left_out else ""
        ov = max(max(st["overshoot_pct"].values()), max(nt["overshoot_pct"].values()))
        text = (f"**{key}**: ST surfaces settle by {max(s_st):.2f} s (paper < 0.8 s: {verdict}); "
                f"NT/ST convergence time, geometric mean over surfaces and angles: {_f(g)}{excluded} "
                f"(paper: NT about 5 % shorter, i.e. 0.95); largest attitude overshoot {ov:.1f} % (paper < 5 %)")
        if st["disturbance_peak_m"] is not None:
            text += (f"; disturbance peak NT/ST {_f(r['disturbance_peak_m'])}, RMS after 20 s NT/ST "
                     f"{_f(r['post_disturbance_rms_m'])} (paper: NT smaller, i.e. < 1)")
        out.append(f"- {text}.")
    return out


def estimator_observations(scenarios: dict[str, dict[str, Any]], other: dict[str, dict[str, Any]]) -> list[str]:
    """Data-driven bullets on each scenario flown again on another estimator (the EKF): its chattering (control
    total variation) against truth's, the NT/ST ratio of it there, its tracking and its estimate error."""
    out = []
    for key, cmp in scenarios.items():
        o = other.get(key)
        if o is None:
            continue
        lab = EST_LABEL.get(o["estimator"], o["estimator"])
        parts = []
        for c in CONTROLLERS:
            g, _n = _geomean([_ratio_of(o["controllers"][c]["control_tv_per_s"][u], cmp["controllers"][c]
                                        ["control_tv_per_s"][u]) for u in ("U1", "U2", "U3", "U4")])
            parts.append(f"{LABEL[c]} {_f(g)}")
        g_nt, _n = _geomean(list(o["nt_over_st"]["control_tv_per_s"].values()))
        err = o["estimate_error"]
        rms = ", ".join(f"{LABEL[c]} {_f(o['controllers'][c]['position_rms_m'], ' m')}" for c in CONTROLLERS)
        out.append(f"- **{key} on the {lab}**: control total variation (chattering) {lab} / truth, geometric mean "
                   f"over U1-U4: {', '.join(parts)}; NT/ST on the {lab}: {_f(g_nt)}; position RMS {rms}; estimate "
                   f"error {_f(err['st_smc']['pos_rms_m'], ' m')} / {_f(err['st_smc']['att_rms_deg'], ' deg')} RMS "
                   f"(ST).")
    return out


def _ratio_of(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None or b == 0.0 else a / b


WHY = """\
Why our numbers differ from the paper's (the design notes are in `../shared/design/` of the project):
- The paper gives no initial conditions, spiral or disturbance, and does not define "converged". S1-S3 and the
  metric t_conv (the last time in the first 10 s outside 2 % of the peak, with a floor) are our choices
  (control.md 3), so its numbers can be bracketed, not matched digit for digit.
- Its NT surface is inconsistent: Table 4's exponent 0.75 contradicts the 1 < p/q < 2 of its own proof; we use
  gamma = 4/3 with the 1/lambda surface, and its reaching-time formula (eq. 21) has a factor 3 where 4 belongs
  (control-research.md 3). Table 3's times are sliding-phase times t_s after s = 0, not the t_conv of s we measure.
- The tabulated position gains diverge in the full cascade on the 6-DOF plant: the physical loop scales them by
  c_pos = 0.1 (control.md 2.7), which makes position surfaces settle in seconds, not the paper's 0.0145-0.09 s.
  The `ideal` rows (the paper-reproduction harness: an instant inner loop, unscaled gains) are the closest to the
  paper's setting.
- "NT about 5 % faster, smaller disturbance effect" holds only for the ideal loop's 5-cm position settling of x
  (control.md 2.9: 0.76 s NT against 3.32 s ST; that figure is not tabulated here, and the t_conv of the surfaces
  above does not show it); in the physical loop ST settles and rejects the disturbance better (control.md 2.9).
  We report the NT/ST ratios instead.
- In S2 and S3 the attitude error is taken against the position loop's moving raw command (sim/app/scenarios.py),
  so its "overshoot" there is a tracking excursion, not the step overshoot of the paper's Fig 5; S1 (regulation
  to zero) is the like-for-like case.
- The equations themselves are taken from control.md, not from the paper's garbled formulas (U3 and U4 change sign
  in FRD, no 1/l on U2 and U3, the discrete super-twisting patches of control.md 2.1; README "Where we differ").
- Missions: the paper prints no clearance, capture time or follow error, only pictures and capture points; the
  altitudes, radii, target speeds and the obstacle velocities (Table 6/7 "c t(i)" read as velocity c, scaled by
  0.1 and reflected at the arena walls) are our choices, and the paper's own mission data are inconsistent
  (control.md 5). The paper's plain Khatib field collides with static obstacles; we fly the velocity-aware,
  predictive field of control.md 4.2-4.3.
"""


def mission_row(m: dict[str, Any], estimator: str) -> list[str]:
    """One row of the mission table: the run's result beside what the paper reports."""
    r = m["result"]
    cap = m["capture_point_enu"]
    return [m["mission"], LABEL.get(m["controller"], m["controller"]), EST_LABEL.get(estimator, estimator),
            _f(r["success"]), _f(r["collided"]), _f(r["min_clearance_m"], " m"), _f(r["capture_time_s"], " s"),
            "-" if cap is None else f"({cap[0]:.1f}, {cap[1]:.1f})", _f(r["follow_median_m"], " m"),
            _f(r["follow_max_m"], " m"), _f(r["max_tilt_deg"], " deg"),
            PAPER_MISSIONS.get(m["mission"], {}).get("paper", "-")]


def render_markdown(data: dict[str, Any]) -> str:
    """report.md from the assembled report data (pure)."""
    by_num = sorted(data["figures"], key=lambda f: (f["figure"] is None, f["figure"] or 0, f["file"]))
    lines = ["# quadsitl report: the paper's figures and tables, reproduced", "",
             "Reproduces *Quadrotor Control for Tracking Moving Target, and Dynamic Obstacle Avoidance Based on "
             "Potential Field Method* (ST-SMC Figs 1-6, NT-ST-SMC Figs 7-12 and Table 3, the avoidance missions "
             "Figs 14-28) with `quadsitl report`. Frames: the code is world NED / body FRD; the 3-D and top-down "
             "pictures show East / North / Up (the paper's x, y, z), the time plots NED / FRD, as labelled.", "",
             f"Generated in {data['wall_time_s']:.1f} s of wall time with {data['jobs']} process(es), vehicle "
             f"profile `{data['profile']}`.", ""]
    primary = data.get("estimator", "truth")
    beside = data.get("beside", {})
    lab = EST_LABEL.get(primary, primary)
    other_lab = ", ".join(EST_LABEL.get(e, e) for e in beside)
    flown = ("the truth (the simulator's state: the paper's full state feedback)" if primary == "truth" else
             "the onboard EKF on the simulator's seeded, noisy sensors")
    again = {m["mission"] for b in beside.values() for m in b["missions"]}
    subset = f" (of the missions: {', '.join(sorted(again)) or 'none'})" if again != {
        m["mission"] for m in data["missions"]} else ""
    lines += [f"Figures and tables flown on {flown}" + (
        f"; the same scenarios and missions{subset} flown again on the {other_lab} (the onboard estimator on the "
        f"simulator's seeded, noisy sensors; the scenarios start the filter at their initial state), its columns "
        f"and rows beside {lab}'s and its estimate error against the truth." if beside else "."), ""]
    fig_run = data.get("figure_scenario")
    lines += ["## Controllers: ST-SMC and NT-ST-SMC", ""]
    if fig_run is not None:
        name, inner = parse_scenario_key(fig_run)
        lines += [f"Figures 1-12 are scenario {name} ({inner} inner loop): "
                  + ("the paper's spiral with disturbance (Figs 6 and 12), a climbing spiral "
                     "p_d = (cos 0.5t, -sin 0.5t, -(11 + 0.1t)) m NED with a force/torque step in 10-15 s and "
                     "sinusoids from 20 s." if name == "S3" else "S3 was not in this report's selection."), ""]
    for f in by_num:
        if f["figure"] is not None and f["figure"] <= 12:
            lines += [f"**Figure {f['figure']}** (paper: *{f['caption']}*). Ours: {f['ours']}.", "",
                      f"![Figure {f['figure']}]({f['file']})", ""]
    lines += ["## Tables: the paper's numbers beside ours", ""]
    other_est = next(iter(beside), None)  # the estimator beside (the EKF), if any
    for key, cmp in data["scenarios"].items():
        name, inner = parse_scenario_key(key)
        lines += [f"### {name}, {inner} inner loop", ""]
        lines += scenario_tables(cmp, beside[other_est]["scenarios"].get(key) if other_est else None)
    if data["scenarios"]:
        lines += ["### Where we agree and where we do not", "", *observations(data["scenarios"]), ""]
        if other_est:
            lines += [*estimator_observations(data["scenarios"], beside[other_est]["scenarios"]), ""]
    lines += [WHY, ""]
    if data["missions"]:
        lines += ["## Obstacle-avoidance missions", "",
                  "Each mission flown in process (`quadsitl simulate`) with both controllers; clearance is the "
                  "true surface distance minus the vehicle radius at every control step, times are mission-clock "
                  "seconds after takeoff. Capture point = where the target was at capture, (East, North) = the "
                  "paper's (x, y).", ""]
        others = {(m["mission"], m["controller"]): m for m in beside[other_est]["missions"]} if other_est else {}
        rows = []
        for m in data["missions"]:
            rows.append(mission_row(m, primary))
            o = others.get((m["mission"], m["controller"]))
            if o is not None:
                rows.append(mission_row(o, other_est))
        lines += _table(["mission", "controller", "estimator", "success", "collided", "min clearance",
                         "capture time", "capture point (E, N)", "follow median", "follow max", "max tilt", "paper"],
                        rows)
        if others:
            lines += [f"Estimate error of the {EST_LABEL.get(other_est, other_est)} mission runs (the estimate "
                      "against the truth at every control step):", ""]
            lines += _table(ERROR_HEAD, [error_row(f"{o['mission']}, {LABEL.get(o['controller'], o['controller'])}",
                                                   o["result"]["estimate_error"]) for o in others.values()])
        pictured = [m for m in data["missions"] if m.get("closest_approach")]
        if pictured:
            lines += ["Closest approach to each obstacle in the pictured runs (the 50 Hz track of the pictures; "
                      "clearance as above). The snapshots (Figs 18-21, 24-26) are top-down pictures at one "
                      "moment each: the paths flown so far, every obstacle where it was then (its path so far "
                      "faint; the one passed in orange), the time in the title. The crossing snapshot is the "
                      "tightest pass of a moving obstacle before capture, the others the start, the capture "
                      "and the end; the paper's own moments are quoted beside each.", ""]
            rows = [[m["mission"], LABEL.get(m["controller"], m["controller"]), c["id"], _f(c["moving"]),
                     f"{c['t_s']:.1f} s", _f(c["clearance_m"], " m"),
                     "({:.1f}, {:.1f})".format(*c["vehicle_enu"]), "({:.1f}, {:.1f})".format(*c["target_enu"])]
                    for m in pictured for c in m["closest_approach"]]
            lines += _table(["mission", "controller", "obstacle", "moves", "time", "clearance", "vehicle (E, N)",
                             "target (E, N)"], rows)
        for f in by_num:
            if f["figure"] is None or f["figure"] > 12:
                label = f"Figure {f['figure']}" if f["figure"] is not None else f["file"]
                shows = f" The paper shows {f['paper_shows']}." if f.get("paper_shows") else ""
                lines += [f"**{label}** (paper: *{f['caption']}*). Ours: {f['ours']}.{shows}", "",
                          f"![{label}]({f['file']})", ""]
    return "\n".join(lines).rstrip() + "\n"


def build_report(out: Path = DEFAULT_OUT, *, jobs: int = 1, scenarios: Sequence[str] = DEFAULT_SCENARIOS,
                 missions: Sequence[str] = DEFAULT_MISSIONS, controllers: Sequence[str] = CONTROLLERS,
                 profile: str = "paper", estimators: Sequence[str] = ESTIMATORS_DEFAULT,
                 beside_missions: Sequence[str] | None = None) -> dict[str, Any]:
    """Run everything, write the PNGs and report.md into `out`; returns the report data (JSON-able).

    The first of `estimators` (truth: the paper's full state feedback; ekf: the onboard EKF) flies the figures
    and the tables (`scenarios`, `missions`); each other one flies the same scenarios and missions again (only
    `beside_missions` of them, if given), without pictures, under `beside[name]` (its rows beside the first's in
    report.md)."""
    from sim.app.simulate import load_checked

    t0 = time.perf_counter()
    if jobs < 1:
        raise ConfigError(f"--jobs: must be >= 1, got {jobs}")
    for c in controllers:
        if c not in CONTROLLERS:
            raise ConfigError(f"controller: must be one of {', '.join(CONTROLLERS)}, got {c!r}")
    ests = list(dict.fromkeys(estimators))
    if not ests or any(e not in ESTIMATORS for e in ests):
        raise ConfigError(f"--estimator: must be one or more of {', '.join(ESTIMATORS)}, got {list(estimators)}")
    primary = ests[0]
    keys = list(dict.fromkeys(scenarios))
    for k in keys:
        parse_scenario_key(k)
    loaded = {p: load_checked(p) for p in dict.fromkeys(str(m) for m in missions)}  # fail fast on a bad file
    again = list(loaded) if beside_missions is None else list(dict.fromkeys(str(m) for m in beside_missions))
    if any(p not in loaded for p in again):
        raise ConfigError(f"--ekf-missions: each must be one of the report's missions ({', '.join(loaded) or 'none'}), "
                          f"got {', '.join(p for p in again if p not in loaded)}")
    out = check_out_dir(Path(out))
    fig_key = FIGURE_SCENARIO if FIGURE_SCENARIO in keys else (keys[0] if keys else None)
    tasks: list[tuple[Callable[..., Any], tuple[Any, ...]]] = []
    for est in ests:
        for p, m in loaded.items():  # the long runs first, so the pool stays busy
            if est != primary and p not in again:
                continue
            plot_ctrl = m.controller if m.controller in controllers else controllers[0]
            tasks += [(mission_job, (p, c, str(out) if c == plot_ctrl and est == primary else None, est))
                      for c in controllers]
    for est in ests:
        for k in sorted(keys, key=lambda k: k.startswith("S1")):
            tasks += [(scenario_job, (k, c, str(out) if k == fig_key and est == primary else None, profile, est))
                      for c in CONTROLLERS]
    log.info("report: %d runs with %d process(es) into %s", len(tasks), jobs, out)
    results = run_jobs(tasks, jobs)

    def tables(est: str) -> tuple[dict[str, Any], list[dict[str, Any]]]:
        sc_res = [r for r in results if "key" in r and r["estimator"] == est]
        ms_res = [r for r in results if "path" in r and r["estimator"] == est]
        scen = {k: assemble_compare(k, {r["controller"]: r["metrics"] for r in sc_res if r["key"] == k}, profile,
                                    est, {r["controller"]: r["estimate_error"] for r in sc_res if r["key"] == k})
                for k in keys}
        rows = [{k: r[k] for k in ("mission", "controller", "path", "result", "capture_point_enu",
                                   "closest_approach")} for r in ms_res]
        return scen, rows

    scen, mission_rows = tables(primary)
    figures = [f for r in results for f in r["figures"]]
    data: dict[str, Any] = {
        "out": str(out),
        "report": str(out / "report.md"),
        "files": [],
        "figures": figures,
        "figure_scenario": fig_key,
        "scenarios": scen,
        "missions": mission_rows,
        "jobs": jobs,
        "profile": profile,
        "wall_time_s": 0.0,
        "estimator": primary,
        "beside": {est: dict(zip(("scenarios", "missions"), tables(est), strict=True)) for est in ests[1:]},
    }
    data["wall_time_s"] = time.perf_counter() - t0
    (out / "report.md").write_text(render_markdown(data))
    data["files"] = [str(out / f["file"]) for f in figures] + [data["report"]]
    log.info("report: wrote %s and %d figures in %.1f s", data["report"], len(figures), data["wall_time_s"])
    return data
