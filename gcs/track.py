"""The flown track of one mission that the plots draw: vehicle, target and obstacle positions (NED). Pure."""

from __future__ import annotations

from dataclasses import dataclass, field

from fc.types import Vec3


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
