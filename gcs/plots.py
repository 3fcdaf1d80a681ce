"""PNG plots of one flown mission (the `plot` extra, matplotlib): a top-down view and a 3-D view.

Vehicle path red, target path dashed green, obstacles drawn where they were: each obstacle's centre path
as a thin grey line and its body as a circle (top-down) or a wireframe sphere (3-D) at the instant it came
closest to the vehicle, with fainter outlines at the start. Axes are East / North / Up for people; the
data are NED and converted here, for the picture only.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from fc.types import Vec3


def _enu(p: Vec3) -> tuple[float, float, float]:
    return (p[1], p[0], -p[2])


def _closest(track: Any) -> dict[str, tuple[int, Vec3, float]]:
    """For each obstacle: (sample index, centre, radius) where it was closest to the vehicle."""
    best: dict[str, tuple[float, int, Vec3, float]] = {}
    for k, (p, obs) in enumerate(zip(track.vehicle, track.obstacles, strict=True)):
        for oid, c, r in obs:
            d = math.dist(p, c) - r
            if oid not in best or d < best[oid][0]:
                best[oid] = (d, k, c, r)
    return {oid: (k, c, r) for oid, (_d, k, c, r) in best.items()}


def plot_flight(run_dir: Path, track: Any, mission: Any) -> list[Path]:
    """Write top_down.png and flight_3d.png into run_dir; returns their paths."""
    veh = [_enu(p) for p in track.vehicle]
    tgt = [_enu(p) for p in track.target]
    ids = [oid for oid, _c, _r in track.obstacles[0]] if track.obstacles else []
    paths = {oid: [_enu(obs[j][1]) for obs in track.obstacles] for j, oid in enumerate(ids)}
    closest = _closest(track)
    title = f"{mission.name}: vehicle (red), target (dashed green), obstacles at closest approach"
    out = []

    fig, ax = plt.subplots(figsize=(8, 8))
    for oid, pts in paths.items():
        ax.plot([p[0] for p in pts], [p[1] for p in pts], color="0.6", lw=0.8)
        _k, c, r = closest[oid]
        e = _enu(c)
        ax.add_patch(plt.Circle((e[0], e[1]), r, color="0.3", alpha=0.35))
        s = pts[0]
        ax.add_patch(plt.Circle((s[0], s[1]), r, fill=False, color="0.5", ls=":", lw=0.8))
        ax.annotate(oid, (e[0], e[1]), ha="center", va="center", fontsize=8)
    ax.plot([p[0] for p in tgt], [p[1] for p in tgt], "g--", lw=1.5, label="target")
    ax.plot([p[0] for p in veh], [p[1] for p in veh], "r-", lw=1.5, label="vehicle")
    ax.plot(veh[0][0], veh[0][1], "ro", ms=4)
    ax.set_aspect("equal")
    ax.set_xlabel("East [m]")
    ax.set_ylabel("North [m]")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="best")
    ax.grid(True, lw=0.3)
    out.append(run_dir / "top_down.png")
    fig.savefig(out[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)

    fig = plt.figure(figsize=(9, 7))
    ax3: Any = fig.add_subplot(projection="3d")
    u, v = np.meshgrid(np.linspace(0.0, 2.0 * np.pi, 17), np.linspace(0.0, np.pi, 9))
    for oid, pts in paths.items():
        ax3.plot([p[0] for p in pts], [p[1] for p in pts], [p[2] for p in pts], color="0.6", lw=0.8)
        _k, c, r = closest[oid]
        e = _enu(c)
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
    out.append(run_dir / "flight_3d.png")
    fig.savefig(out[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out
