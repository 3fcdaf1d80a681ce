"""Mission judge: clearance, capture, follow, tilt and saturation figures and the verdict of interfaces.md 1. Pure.

One judge for both ways of flying a mission: `quadsitl simulate` feeds it every control step from the
in-process plant, the gcs feeds it the sim referee's reports (true state, 20 ms intervals) over Zenoh.
Times are mission-clock seconds. Follow figures count from capture + FOLLOW_SETTLE_S on.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

FOLLOW_SETTLE_S = 5.0


@dataclass
class Judge:
    """Accumulates one mission's figures; `result()` gives the mission result object."""

    capture_radius_m: float
    capture_within_s: float
    follow_radius_m: float
    follow_median_m: float
    min_clearance_req_m: float
    min_clearance_m: float = math.inf
    nearest_id: str | None = None
    contact: bool = False
    capture_time_s: float | None = None
    follow: list[tuple[float, float]] = field(default_factory=list)
    max_tilt_deg: float = 0.0
    saturated_steps: int = 0
    steps: int = 0

    @classmethod
    def for_mission(cls, mission: Any) -> Judge:
        """A judge with the criteria of a loaded mission's `success:` section."""
        sc = mission.success
        return cls(sc.capture_radius_m, sc.capture_within_s, sc.follow_radius_m, sc.follow_median_m,
                   sc.min_clearance_m)

    def clearance(self, c_m: float, obstacle_id: str | None = None) -> None:
        """A clearance sample [m] (< 0 is contact)."""
        if c_m < self.min_clearance_m:
            self.min_clearance_m = c_m
            self.nearest_id = obstacle_id
        if c_m < 0.0:
            self.contact = True

    def obstacles(self, p_ned_m: Sequence[float], obstacles: Iterable[Any], r_vehicle_m: float
                  ) -> tuple[float, str | None] | None:
        """Clearance of a vehicle at p to the nearest of `obstacles` (Obstacle), recorded; None if none."""
        c_min, nearest = math.inf, None
        for o in obstacles:
            c = math.dist(p_ned_m, o.p_ned_m) - o.radius_m - r_vehicle_m
            if c < c_min:
                c_min, nearest = c, o.id
        if nearest is None:
            return None
        self.clearance(c_min, nearest)
        return c_min, nearest

    def target_distance(self, t_s: float, d_m: float) -> None:
        """Distance from the vehicle to the target at mission time t_s."""
        if self.capture_time_s is None and d_m <= self.capture_radius_m:
            self.capture_time_s = t_s
        self.follow.append((t_s, d_m))

    def attitude(self, tilt_deg: float, saturated_steps: int = 0, steps: int = 1) -> None:
        """Tilt [deg] and how many of `steps` control steps had a saturated mixer."""
        if tilt_deg > self.max_tilt_deg:
            self.max_tilt_deg = tilt_deg
        self.saturated_steps += saturated_steps
        self.steps += steps

    def follow_stats(self) -> tuple[float | None, float | None]:
        """Median and max target distance from capture + FOLLOW_SETTLE_S on (None before a capture)."""
        if self.capture_time_s is None:
            return None, None
        ds = [d for t, d in self.follow if t >= self.capture_time_s + FOLLOW_SETTLE_S]
        if not ds:
            return None, None
        return statistics.median(ds), max(ds)

    def result(self, mission: str, controller: str, *, started: bool, sim_time_s: float,
               wall_time_s: float) -> dict[str, Any]:
        """The mission result object of interfaces.md 1 (`started`: the mission clock ever started)."""
        median, fmax = self.follow_stats()
        clearance = self.min_clearance_m if math.isfinite(self.min_clearance_m) else None
        collided = self.contact or (clearance is not None and clearance < 0.0)
        success = (
            started
            and not collided
            and (clearance is None or clearance >= self.min_clearance_req_m)
            and self.capture_time_s is not None
            and self.capture_time_s <= self.capture_within_s
            and median is not None and median <= self.follow_median_m
            and fmax is not None and fmax <= self.follow_radius_m
        )
        return {
            "mission": mission,
            "controller": controller,
            "success": bool(success),
            "collided": bool(collided),
            "min_clearance_m": clearance,
            "capture_time_s": self.capture_time_s,
            "follow_median_m": median,
            "follow_max_m": fmax,
            "max_tilt_deg": self.max_tilt_deg,
            "motor_saturation_fraction": self.saturated_steps / self.steps if self.steps else 0.0,
            "sim_time_s": sim_time_s,
            "wall_time_s": wall_time_s,
        }


def tilt_deg(roll_rad: float, pitch_rad: float) -> float:
    """Angle between body z and world z [deg] from roll and pitch."""
    return math.degrees(math.acos(max(-1.0, min(1.0, math.cos(roll_rad) * math.cos(pitch_rad)))))


def format_value(v: Any) -> str:
    """One result value for people: floats to 4 significant digits, None as "-", a dict as `key value, ...`."""
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}" if math.isfinite(v) else str(v)
    if isinstance(v, dict):
        return ", ".join(f"{k} {format_value(x)}" for k, x in v.items())
    return str(v)


def format_result(res: dict[str, Any]) -> str:
    """A mission result as aligned `key value` lines."""
    return "\n".join(f"{k:<28} {format_value(v)}" for k, v in res.items())
