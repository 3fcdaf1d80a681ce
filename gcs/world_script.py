"""World model of a mission (interfaces.md 6): target and obstacle states, NED, as exact functions of time. Pure.

Every motion is closed-form, so a snapshot can be taken at any time in any order; the motions are in
gcs/README.md.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

from fc.contracts.types import ZERO3, Obstacle, Vec3, WorldSnapshot

if TYPE_CHECKING:
    from fc.contracts.mission_file import ArenaSpec, Mission, MotionSpec

TARGET_ID = "target"


class Motion(Protocol):
    """A trajectory: position [m] and velocity [m/s], NED, at time t >= 0 [s]."""

    def state(self, t_s: float) -> tuple[Vec3, Vec3]: ...


class StaticMotion:
    __slots__ = ("p",)

    def __init__(self, p: Vec3) -> None:
        self.p = p

    def state(self, t_s: float) -> tuple[Vec3, Vec3]:
        return self.p, ZERO3


class LinearMotion:
    """p0 + v min(t, t_stop); velocity v before t_stop and 0 from then on."""

    __slots__ = ("p0", "t_stop", "v")

    def __init__(self, p0: Vec3, v: Vec3, stop_at: Vec3 | None = None) -> None:
        self.p0, self.v = p0, v
        v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
        if stop_at is None or v2 == 0.0:
            self.t_stop = math.inf
        else:
            dot = sum((stop_at[k] - p0[k]) * v[k] for k in range(3))
            self.t_stop = max(dot / v2, 0.0)

    def state(self, t_s: float) -> tuple[Vec3, Vec3]:
        p0, v = self.p0, self.v
        if t_s >= self.t_stop:
            t = self.t_stop
            return (p0[0] + v[0] * t, p0[1] + v[1] * t, p0[2] + v[2] * t), ZERO3
        return (p0[0] + v[0] * t_s, p0[1] + v[1] * t_s, p0[2] + v[2] * t_s), v


class WaypointMotion:
    """Piecewise-linear path start -> points at constant speed; holds the end, or loops back to the start."""

    __slots__ = ("_cum", "_dirs", "_pts", "length_m", "loop", "speed")

    def __init__(self, start: Vec3, points: tuple[Vec3, ...], speed_m_s: float, loop: bool) -> None:
        path = [start, *points]
        if loop:
            path.append(start)
        self.speed, self.loop = speed_m_s, loop
        self._pts: list[Vec3] = [path[0]]
        self._dirs: list[Vec3] = []
        self._cum: list[float] = [0.0]
        for b in path[1:]:
            a = self._pts[-1]
            seg = math.dist(a, b)
            if seg <= 0.0:
                continue
            self._dirs.append(((b[0] - a[0]) / seg, (b[1] - a[1]) / seg, (b[2] - a[2]) / seg))
            self._pts.append(b)
            self._cum.append(self._cum[-1] + seg)
        self.length_m = self._cum[-1]

    def state(self, t_s: float) -> tuple[Vec3, Vec3]:
        if self.length_m <= 0.0 or self.speed <= 0.0:
            return self._pts[0], ZERO3
        s = self.speed * t_s
        if self.loop:
            s = math.fmod(s, self.length_m)
        elif s >= self.length_m:
            return self._pts[-1], ZERO3
        i = min(bisect.bisect_right(self._cum, s) - 1, len(self._dirs) - 1)
        a, u, ds = self._pts[i], self._dirs[i], s - self._cum[i]
        sp = self.speed
        return (a[0] + u[0] * ds, a[1] + u[1] * ds, a[2] + u[2] * ds), (u[0] * sp, u[1] * sp, u[2] * sp)


class CircleMotion:
    """Horizontal circle at the centre's height: angle a0 + w t from North towards East."""

    __slots__ = ("a0", "c", "r", "w")

    def __init__(self, start: Vec3, center: Vec3, radius_m: float, angular_speed_rad_s: float) -> None:
        self.c, self.r, self.w = center, radius_m, angular_speed_rad_s
        dn, de = start[0] - center[0], start[1] - center[1]
        self.a0 = math.atan2(de, dn) if (dn or de) else 0.0

    def state(self, t_s: float) -> tuple[Vec3, Vec3]:
        a = self.a0 + self.w * t_s
        ca, sa = math.cos(a), math.sin(a)
        c, r, rw = self.c, self.r, self.r * self.w
        return (c[0] + r * ca, c[1] + r * sa, c[2]), (-rw * sa, rw * ca, 0.0)


def fold(x: float, lo: float, hi: float) -> tuple[float, float]:
    """Map an unbounded coordinate into [lo, hi] by reflection; returns (position, velocity sign)."""
    span = hi - lo
    if not span > 0.0:
        return lo, 0.0
    m = (x - lo) % (2.0 * span)
    if m <= span:
        return lo + m, 1.0
    return lo + 2.0 * span - m, -1.0


class ReflectedMotion:
    """A straight-line motion folded into an axis-aligned box (specular reflection at the walls)."""

    __slots__ = ("hi", "inner", "lo")

    def __init__(self, inner: LinearMotion, lo: Vec3, hi: Vec3) -> None:
        self.inner, self.lo, self.hi = inner, lo, hi

    def state(self, t_s: float) -> tuple[Vec3, Vec3]:
        p, v = self.inner.state(t_s)
        x, sx = fold(p[0], self.lo[0], self.hi[0])
        y, sy = fold(p[1], self.lo[1], self.hi[1])
        z, sz = fold(p[2], self.lo[2], self.hi[2])
        return (x, y, z), (v[0] * sx, v[1] * sy, v[2] * sz)


def _scaled(v: Vec3, s: float) -> Vec3:
    return (v[0] * s, v[1] * s, v[2] * s)


def _linear(start: Vec3, spec: MotionSpec, scale: float) -> Motion:
    assert spec.velocity is not None
    return LinearMotion(start, _scaled(spec.velocity, scale), spec.stop_at)


def _waypoints(start: Vec3, spec: MotionSpec, scale: float) -> Motion:
    assert spec.points is not None and spec.speed is not None
    return WaypointMotion(start, spec.points, spec.speed * scale, bool(spec.loop))


def _circle(start: Vec3, spec: MotionSpec, scale: float) -> Motion:
    assert spec.center is not None and spec.radius is not None and spec.angular_speed is not None
    return CircleMotion(start, spec.center, spec.radius, spec.angular_speed * scale)


# One row per motion type of the mission file (fc.contracts.mission_file.MotionType): a new type is one row.
MOTIONS: dict[str, Callable[[Vec3, MotionSpec, float], Motion]] = {
    "static": lambda start, _spec, _scale: StaticMotion(start),
    "linear": _linear,
    "waypoints": _waypoints,
    "circle": _circle,
}


def motion_from_spec(start: Vec3, spec: MotionSpec | None, scale: float = 1.0) -> Motion:
    """The motion a (NED) MotionSpec describes, speeds multiplied by `scale`; None is static."""
    if spec is None:
        return StaticMotion(start)
    build = MOTIONS.get(spec.type)
    if build is None:
        raise ValueError(f"unknown motion type {spec.type!r}")
    return build(start, spec, scale)


class WorldScript:
    """Target and obstacles of a loaded (NED) Mission as functions of the mission clock."""

    def __init__(self, mission: Mission) -> None:
        self.name = mission.name
        self.duration_s = mission.duration_s
        self._target = motion_from_spec(mission.target.start, mission.target.motion)
        scale = mission.obstacles.velocity_scale
        arena: ArenaSpec | None = mission.arena
        reflect = arena is not None and arena.boundary == "reflect"
        self._obstacles: list[tuple[str, float, Motion]] = []
        for item in mission.obstacles.items:
            if item.velocity is not None:
                motion: Motion = LinearMotion(item.position, _scaled(item.velocity, scale))
            else:
                motion = motion_from_spec(item.position, item.motion, scale)
            if reflect and isinstance(motion, LinearMotion):
                assert arena is not None
                motion = ReflectedMotion(motion, arena.min, arena.max)
            self._obstacles.append((item.id, item.radius, motion))

    def target_at(self, t_s: float) -> Obstacle:
        p, v = self._target.state(max(t_s, 0.0))
        return Obstacle(TARGET_ID, p, v, 0.0)

    def obstacles_at(self, t_s: float) -> tuple[Obstacle, ...]:
        t = max(t_s, 0.0)
        out = []
        for oid, radius, motion in self._obstacles:
            p, v = motion.state(t)
            out.append(Obstacle(oid, p, v, radius))
        return tuple(out)

    def snapshot(self, t_s: float) -> WorldSnapshot:
        """Everything at mission time `t_s` [s], NED."""
        return WorldSnapshot(t_s, self.target_at(t_s), self.obstacles_at(t_s))
