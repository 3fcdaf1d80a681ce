"""PNG plots of one flown mission (the `plot` extra, matplotlib): a top-down view, a 3-D view and snapshots.

Vehicle path red, target path dashed green, obstacles drawn where they were: each obstacle's centre path
as a thin grey line and its body as a circle (top-down) or a wireframe sphere (3-D) at the instant it came
closest to the vehicle, with fainter outlines at the start. A snapshot is the top-down view at one instant:
the paths flown so far and every obstacle where it was then. Axes are East / North / Up for people; the
data are NED and converted here, for the picture only.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from gcs.track import closest_approach, ned_to_enu

Enu = tuple[float, float, float]


def _paths(track: Any, end: int | None = None) -> dict[str, list[Enu]]:
    """Each obstacle's centre path (East, North, Up) over the samples before `end` (all by default)."""
    ids = [oid for oid, _c, _r in track.obstacles[0]] if track.obstacles else []
    return {oid: [ned_to_enu(obs[j][1]) for obs in track.obstacles[:end]] for j, oid in enumerate(ids)}


def _top_down(ax: Any, veh: list[Enu], tgt: list[Enu], paths: dict[str, list[Enu]],
              bodies: dict[str, tuple[Enu, float]], title: str, path_colour: str = "0.6",
              highlight: str | None = None) -> None:
    """One East/North axis: obstacle centre paths, their bodies (id -> (centre, radius)) as circles, the
    target path dashed green, the vehicle path red with its start marked, labelled, equal aspect."""
    for pts in paths.values():
        ax.plot([p[0] for p in pts], [p[1] for p in pts], color=path_colour, lw=0.8)
    for oid, (e, r) in bodies.items():
        colour = "tab:orange" if oid == highlight else "0.3"
        ax.add_patch(plt.Circle((e[0], e[1]), r, color=colour, alpha=0.35))
        ax.annotate(oid, (e[0], e[1]), ha="center", va="center", fontsize=8)
    ax.plot([p[0] for p in tgt], [p[1] for p in tgt], "g--", lw=1.5, label="target")
    ax.plot([p[0] for p in veh], [p[1] for p in veh], "r-", lw=1.5, label="vehicle")
    ax.plot(veh[0][0], veh[0][1], "ro", ms=4)
    ax.set_aspect("equal")
    ax.set_xlabel("East [m]")
    ax.set_ylabel("North [m]")
    ax.set_title(title, fontsize=9)
    ax.grid(True, lw=0.3)


def _save(fig: Any, path: Path) -> Path:
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_flight(run_dir: Path, track: Any, mission: Any) -> list[Path]:
    """Write top_down.png and flight_3d.png into run_dir; returns their paths."""
    veh = [ned_to_enu(p) for p in track.vehicle]
    tgt = [ned_to_enu(p) for p in track.target]
    paths = _paths(track)
    closest = closest_approach(track)
    title = f"{mission.name}: vehicle (red), target (dashed green), obstacles at closest approach"
    out = []

    fig, ax = plt.subplots(figsize=(8, 8))
    for oid, pts in paths.items():
        s, r = pts[0], closest[oid][2]
        ax.add_patch(plt.Circle((s[0], s[1]), r, fill=False, color="0.5", ls=":", lw=0.8))
    _top_down(ax, veh, tgt, paths, {oid: (ned_to_enu(c), r) for oid, (_k, c, r, _d) in closest.items()}, title)
    ax.legend(loc="best")
    out.append(_save(fig, run_dir / "top_down.png"))

    fig = plt.figure(figsize=(9, 7))
    ax3: Any = fig.add_subplot(projection="3d")
    u, v = np.meshgrid(np.linspace(0.0, 2.0 * np.pi, 17), np.linspace(0.0, np.pi, 9))
    for oid, pts in paths.items():
        ax3.plot([p[0] for p in pts], [p[1] for p in pts], [p[2] for p in pts], color="0.6", lw=0.8)
        _k, c, r, _d = closest[oid]
        e = ned_to_enu(c)
        ax3.plot_wireframe(e[0] + r * np.cos(u) * np.sin(v), e[1] + r * np.sin(u) * np.sin(v),
                           e[2] + r * np.cos(v), color="0.35", lw=0.4)
    ax3.plot([p[0] for p in tgt], [p[1] for p in tgt], [p[2] for p in tgt], "g--", lw=1.5, label="target")
    ax3.plot([p[0] for p in veh], [p[1] for p in veh], [p[2] for p in veh], "r-", lw=1.5, label="vehicle")
    xyz = [p for pts in [veh, tgt, *paths.values()] for p in pts]
    span = [max(p[k] for p in xyz) - min(p[k] for p in xyz) for k in range(3)]
    ax3.set_box_aspect([max(s, 1.0) for s in span])  # metres look like metres on every axis
    ax3.set_xlabel("East [m]")
    ax3.set_ylabel("North [m]")
    ax3.set_zlabel("Up [m]")
    ax3.set_title(title, fontsize=9)
    ax3.legend(loc="upper left")
    out.append(_save(fig, run_dir / "flight_3d.png"))
    return out


def plot_snapshot(path: Path, track: Any, k: int, title: str, highlight: str | None = None) -> Path:
    """Write the top-down picture of sample k to `path`: vehicle and target paths up to it, each obstacle as a
    circle of its radius where it was then (its path so far faint; `highlight` in orange), the vehicle and
    the target marked where they are. Axes cover the whole mission, so a mission's snapshots line up."""
    if not 0 <= k < len(track.t_s):
        raise ValueError(f"snapshot sample {k} outside the track (0..{len(track.t_s) - 1})")
    veh = [ned_to_enu(p) for p in track.vehicle[: k + 1]]
    tgt = [ned_to_enu(p) for p in track.target[: k + 1]]
    bodies = {oid: (ned_to_enu(c), r) for oid, c, r in track.obstacles[k]}
    fig, ax = plt.subplots(figsize=(8, 8))
    _top_down(ax, veh, tgt, _paths(track, k + 1), bodies, title, path_colour="0.8", highlight=highlight)
    ax.plot(tgt[-1][0], tgt[-1][1], "g*", ms=11, label="target now")
    ax.plot(veh[-1][0], veh[-1][1], "o", color="red", mec="black", ms=7, label="vehicle now")
    r_max = max((r for _oid, _c, r in track.obstacles[k]), default=0.0)
    pts = [ned_to_enu(p) for p in track.vehicle + track.target] + [p for ps in _paths(track).values() for p in ps]
    lo = [min(p[i] for p in pts) - r_max - 1.0 for i in (0, 1)]
    hi = [max(p[i] for p in pts) + r_max + 1.0 for i in (0, 1)]
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.legend(loc="best", fontsize=8)
    return _save(fig, path)
