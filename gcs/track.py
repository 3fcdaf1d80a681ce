"""The flown track of one mission that the plots draw: vehicle, target and obstacle positions (NED). Pure."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from fc.contracts.types import Vec3


def ned_to_enu(p: Vec3) -> tuple[float, float, float]:
    """(East, North, Up) of a NED vector: for the pictures only (the code stays NED)."""
    return (float(p[1]), float(p[0]), -float(p[2]))


@dataclass
class Track:
    """What gcs.plots.plot_flight needs: vehicle, target and obstacle positions (NED) over the mission clock."""

    t_s: list[float] = field(default_factory=list)
    vehicle: list[Vec3] = field(default_factory=list)
    target: list[Vec3] = field(default_factory=list)
    obstacles: list[list[tuple[str, Vec3, float]]] = field(default_factory=list)  # (id, centre, radius) each


def closest_approach(track: Track, end: int | None = None) -> dict[str, tuple[int, Vec3, float, float]]:
    """For each obstacle, over the samples before `end` (all by default): (sample index, centre, radius,
    surface distance to the vehicle's centre) where it came closest to the vehicle; the first such sample."""
    best: dict[str, tuple[float, int, Vec3, float]] = {}
    for k, (p, obs) in enumerate(zip(track.vehicle[:end], track.obstacles[:end], strict=True)):
        for oid, c, r in obs:
            d = math.dist(p, c) - r
            if oid not in best or d < best[oid][0]:
                best[oid] = (d, k, c, r)
    return {oid: (k, c, r, d) for oid, (d, k, c, r) in best.items()}


def moving_obstacles(track: Track) -> set[str]:
    """The obstacles whose centre moves during the track."""
    first = {oid: c for oid, c, _r in track.obstacles[0]} if track.obstacles else {}
    return {oid for obs in track.obstacles for oid, c, _r in obs if math.dist(c, first[oid]) > 1e-6}
