"""Strict mission-file loader (interfaces.md 6): YAML -> frozen `Mission`, converted to NED once. Pure.

Errors are ConfigErrors naming the file and the dotted key; `config_overrides` is what a mission sets in the
fc. The checks and the ENU conversion are in gcs/README.md.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

from fc.contracts.faults import FaultSpec
from fc.contracts.names import ControllerName
from fc.contracts.schema import ConfigError, from_dict, num, read_yaml
from fc.contracts.types import Vec3

MotionType = Literal["static", "linear", "waypoints", "circle"]
ARENA_FENCE_MARGIN_M = 5.0  # the fc's fence box lies this far beyond a mission's arena [m]

_MOTION_KEYS: Mapping[str, tuple[tuple[str, ...], tuple[str, ...]]] = MappingProxyType({
    # type: (required keys, optional keys) besides `type`
    "static": ((), ()),
    "linear": (("velocity",), ("stop_at",)),
    "waypoints": (("speed", "points"), ("loop",)),
    "circle": (("center", "radius", "angular_speed"), ()),
})


@dataclass(frozen=True, slots=True)
class MotionSpec:
    """How a target or obstacle moves from its start point (keys depend on `type`)."""

    type: MotionType = "static"
    velocity: Vec3 | None = None  # linear: constant velocity [m/s]
    stop_at: Vec3 | None = None  # linear: stop when the point's projection on the line is reached [m]
    speed: float | None = num(None, lo=0.0, unit="m/s", doc="waypoints: path speed")
    points: tuple[Vec3, ...] | None = None  # waypoints: visited in order after the start point [m]
    loop: bool | None = None  # waypoints: after the last point return to the start and repeat
    center: Vec3 | None = None  # circle: centre; the circle is horizontal at the centre's height [m]
    radius: float | None = num(None, lo=0.0, lo_open=True, unit="m", doc="circle radius")
    angular_speed: float | None = num(None, unit="rad/s", doc="circle: about the frame's +z axis")

    def validate(self) -> None:
        required, optional = _MOTION_KEYS[self.type]
        for name in ("velocity", "stop_at", "speed", "points", "loop", "center", "radius", "angular_speed"):
            value = getattr(self, name)
            if value is None and name in required:
                raise ConfigError(f"{name}: missing required key for type {self.type}")
            if value is not None and name not in required and name not in optional:
                raise ConfigError(f"{name}: not a key of type {self.type} (allowed: {', '.join(required + optional)})")
        if self.type == "waypoints" and not self.points:
            raise ConfigError("points: needs at least one point")


@dataclass(frozen=True, slots=True)
class VehicleSpec:
    """Where the vehicle starts and how high it takes off."""

    spawn: Vec3  # on the ground [m]
    takeoff_alt_m: float = num(lo=0.0, lo_open=True, hi=1000.0, unit="m", doc="height above spawn")
    radius_m: float = num(0.4, lo=0.0, lo_open=True, hi=10.0, unit="m", doc="collision radius")


@dataclass(frozen=True, slots=True)
class TargetSpec:
    """The point the vehicle captures and follows."""

    start: Vec3  # [m]
    motion: MotionSpec = field(default_factory=MotionSpec)


@dataclass(frozen=True, slots=True)
class ObstacleItem:
    """A sphere with either a constant `velocity` or a `motion`."""

    id: str
    position: Vec3  # centre at t = 0 [m]
    radius: float = num(lo=0.0, lo_open=True, hi=1000.0, unit="m")
    velocity: Vec3 | None = None  # constant velocity before velocity_scale [m/s]
    motion: MotionSpec | None = None

    def validate(self) -> None:
        if (self.velocity is None) == (self.motion is None):
            which = "both" if self.velocity is not None else "neither"
            raise ConfigError(f"velocity: give exactly one of velocity or motion (got {which})")


@dataclass(frozen=True, slots=True)
class ObstaclesSpec:
    """The obstacle set."""

    velocity_scale: float = num(1.0, lo=0.0, hi=100.0, doc="multiplies every obstacle velocity and speed")
    velocity_table: str | None = None  # the paper's table, verbatim; documentation only
    items: tuple[ObstacleItem, ...] = ()

    def validate(self) -> None:
        seen: dict[str, int] = {}
        for i, item in enumerate(self.items):
            if item.id in seen:
                raise ConfigError(f"items[{i}].id: duplicate obstacle id {item.id!r} (also items[{seen[item.id]}])")
            seen[item.id] = i


@dataclass(frozen=True, slots=True)
class ArenaSpec:
    """Axis-aligned box the obstacles live in."""

    min: Vec3  # [m]
    max: Vec3  # [m]
    boundary: Literal["reflect", "none"] = "none"

    def validate(self) -> None:
        for k in range(3):
            if not self.min[k] < self.max[k]:
                raise ConfigError(f"max[{k}]: must be > min[{k}] ({self.min[k]}), got {self.max[k]}")

    def contains(self, p: Vec3) -> bool:
        return all(self.min[k] <= p[k] <= self.max[k] for k in range(3))


@dataclass(frozen=True, slots=True)
class SuccessSpec:
    """Pass criteria of a mission run (control.md 5)."""

    capture_radius_m: float = num(1.0, lo=0.0, lo_open=True, unit="m")
    capture_within_s: float = num(60.0, lo=0.0, lo_open=True, unit="s")
    follow_radius_m: float = num(2.0, lo=0.0, lo_open=True, unit="m")
    min_clearance_m: float = num(0.0, lo=-100.0, hi=100.0, unit="m")
    follow_median_m: float = num(0.5, lo=0.0, lo_open=True, unit="m")


def _frozen_mapping() -> Mapping[str, Any]:
    return MappingProxyType({})


@dataclass(frozen=True, slots=True)
class Mission:
    """A loaded mission; every vector is NED (whatever `frame` the file was written in)."""

    name: str
    frame: Literal["enu", "ned"]  # the file's frame; the fields below are already NED
    duration_s: float = num(lo=0.0, lo_open=True, hi=1e6, unit="s", doc="mission clock limit")
    vehicle: VehicleSpec
    target: TargetSpec
    description: str = ""
    controller: ControllerName = "nt_st_smc"
    obstacles: ObstaclesSpec = field(default_factory=ObstaclesSpec)
    arena: ArenaSpec | None = None
    success: SuccessSpec = field(default_factory=SuccessSpec)
    apf: Mapping[str, Any] = field(default_factory=_frozen_mapping)  # fc.avoidance.config.ApfConfig field overrides
    disturbance: Mapping[str, Any] = field(default_factory=_frozen_mapping)  # raw, for sim.plant.disturbances
    faults: tuple[FaultSpec, ...] = ()  # injected sensor faults (sim side; vectors named in their frame, as given)
    source: str = ""  # the file it came from


# ---------------------------------------------------------------------- what a mission sets in the fc
def config_overrides(mission: Mission, controller: str | None = None) -> tuple[tuple[str, Any], ...]:
    """The fc config (dotted path, value) pairs a mission sets, in the order the gcs sends them as parameters.

    The controller (`controller` overrides the mission's), the vehicle radius as the planner's r_uav_m (it
    wins over an `apf: r_uav_m`), the takeoff height, the `apf:` overrides, then with an `arena` the fence
    box about the spawn (home): the arena and the spawn's column, ARENA_FENCE_MARGIN_M further out.
    """
    pairs: list[tuple[str, Any]] = [("controller", controller or mission.controller),
                                    ("apf.r_uav_m", mission.vehicle.radius_m),
                                    ("nav.takeoff_alt_m", mission.vehicle.takeoff_alt_m)]
    pairs += [(f"apf.{k}", v) for k, v in mission.apf.items() if k != "r_uav_m"]
    arena = mission.arena
    if arena is not None:  # the fc's fence box about home (the spawn), the arena and the spawn column plus a margin
        sp, m = mission.vehicle.spawn, ARENA_FENCE_MARGIN_M
        for axis, k in (("n", 0), ("e", 1), ("d", 2)):
            pairs += [(f"fence.box_{axis}_min_m", min(arena.min[k], sp[k]) - sp[k] - m),
                      (f"fence.box_{axis}_max_m", max(arena.max[k], sp[k]) - sp[k] + m)]
    return tuple(pairs)


# ---------------------------------------------------------------------- loading
def load_mission(path: str | Path, *, apf_schema: type | None = None) -> Mission:
    """Read and validate a mission file; returns it in NED. Raises ConfigError naming the file and key.

    `apf_schema` (fc.avoidance.config.ApfConfig) validates the `apf:` overrides fully; see gcs/README.md ("The
    mission file loader").
    """
    return parse_mission(read_yaml(path), source=str(path), apf_schema=apf_schema)


def parse_mission(data: Any, *, source: str = "<mission>", apf_schema: type | None = None) -> Mission:
    """Validate a mission mapping (as read from YAML) and convert it to NED."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: <root>: must be a mapping, got {type(data).__name__}")
    raw = dict(data)
    apf_raw = raw.pop("apf", None)
    dist_raw = raw.pop("disturbance", None)
    if "source" in raw:
        raise ConfigError(f"{source}: source: unknown key")
    m = from_dict(Mission, raw, source=source)
    apf = _check_apf(apf_raw, source, apf_schema)
    disturbance = _check_mapping(dist_raw, source, "disturbance")
    _check_geometry(m, source)
    m = dataclasses.replace(m, apf=apf, disturbance=disturbance, source=source)
    return to_ned(m) if m.frame == "enu" else m


def _freeze(value: Any) -> Any:
    if isinstance(value, Mapping):
        return MappingProxyType({k: _freeze(v) for k, v in value.items()})
    if isinstance(value, (list, tuple)):
        return tuple(_freeze(v) for v in value)
    return value


def _check_mapping(value: Any, source: str, key: str) -> Mapping[str, Any]:
    if value is None:
        return MappingProxyType({})
    if not isinstance(value, Mapping):
        raise ConfigError(f"{source}: {key}: must be a mapping, got {type(value).__name__}")
    for k in value:
        if not isinstance(k, str):
            raise ConfigError(f"{source}: {key}.{k}: keys must be strings")
    return _freeze(value)


def _check_apf(value: Any, source: str, schema: type | None) -> Mapping[str, Any]:
    overrides = _check_mapping(value, source, "apf")
    if schema is None:
        for k, v in overrides.items():
            if isinstance(v, bool) or isinstance(v, str):
                continue
            if not isinstance(v, (int, float)):
                raise ConfigError(f"{source}: apf.{k}: must be a number, string or boolean, got {v!r}")
            if not math.isfinite(v):
                raise ConfigError(f"{source}: apf.{k}: must be a finite number, got {v}")
        return overrides
    cfg = from_dict(schema, dict(overrides), source=source, prefix="apf")
    # keep the converted values (ints given for floats become floats) of the keys actually given
    return MappingProxyType({k: getattr(cfg, k) for k in overrides})


def _motion_points(start: Vec3, motion: MotionSpec, duration_s: float) -> list[tuple[str, Vec3]]:
    """Points a motion reaches (for the arena check), each with the key it comes from."""
    pts: list[tuple[str, Vec3]] = [("start", start)]
    if motion.type == "linear" and motion.velocity is not None:
        v = motion.velocity
        if motion.stop_at is not None:
            t_stop = _linear_stop_time(start, v, motion.stop_at)
            t_end = min(t_stop, duration_s)
            key = "motion.stop_at" if t_stop <= duration_s else "motion.velocity"
        else:
            t_end, key = duration_s, "motion.velocity"
        pts.append((key, (start[0] + v[0] * t_end, start[1] + v[1] * t_end, start[2] + v[2] * t_end)))
    elif motion.type == "waypoints" and motion.points:
        pts.extend((f"motion.points[{i}]", p) for i, p in enumerate(motion.points))
    elif motion.type == "circle" and motion.center is not None and motion.radius is not None:
        cx, cy, cz = motion.center
        r = motion.radius
        pts.extend(("motion.radius", q) for q in ((cx + r, cy, cz), (cx - r, cy, cz), (cx, cy + r, cz),
                                                  (cx, cy - r, cz)))
    return pts


def _linear_stop_time(start: Vec3, v: Vec3, stop_at: Vec3) -> float:
    """Time at which start + v t reaches the projection of stop_at on the line (inf without motion)."""
    v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    if v2 <= 0.0:
        return math.inf
    return ((stop_at[0] - start[0]) * v[0] + (stop_at[1] - start[1]) * v[1] + (stop_at[2] - start[2]) * v[2]) / v2


def _check_motion(start: Vec3, motion: MotionSpec, source: str, key: str) -> None:
    if motion.type == "linear" and motion.velocity is not None and motion.stop_at is not None:
        if _linear_stop_time(start, motion.velocity, motion.stop_at) < 0.0:
            raise ConfigError(f"{source}: {key}.stop_at: lies behind the start point along the velocity")


def _check_geometry(m: Mission, source: str) -> None:
    """Cross-field checks, in the file's frame (distances and box membership do not depend on it)."""
    _check_motion(m.target.start, m.target.motion, source, "target.motion")
    spawn, r_veh = m.vehicle.spawn, m.vehicle.radius_m
    for i, item in enumerate(m.obstacles.items):
        key = f"obstacles.items[{i}]"
        if item.motion is not None:
            _check_motion(item.position, item.motion, source, f"{key}.motion")
        dist = math.dist(spawn, item.position)
        if dist <= item.radius + r_veh:
            raise ConfigError(
                f"{source}: {key}.position: obstacle {item.id!r} overlaps the spawn point {list(spawn)} "
                f"(centre distance {dist:.3g} m <= radius {item.radius} + vehicle radius {r_veh} m)")
    arena = m.arena
    if arena is None:
        return
    for key, p in _motion_points(m.target.start, m.target.motion, m.duration_s):
        if not arena.contains(p):
            raise ConfigError(f"{source}: target.{key}: target point {[round(x, 6) for x in p]} is outside the "
                              f"arena {list(arena.min)}..{list(arena.max)}")
    if arena.boundary == "reflect":
        for i, item in enumerate(m.obstacles.items):
            reflected = item.velocity is not None or (item.motion is not None and item.motion.type == "linear")
            if reflected and not arena.contains(item.position):
                raise ConfigError(f"{source}: obstacles.items[{i}].position: obstacle {item.id!r} starts outside "
                                  f"the arena, which `boundary: reflect` cannot fold back")


# ---------------------------------------------------------------------- ENU -> NED
def enu_to_ned(v: Vec3) -> Vec3:
    """NED = (y_enu, x_enu, -z_enu), for positions and velocities alike (control.md 0)."""
    return (v[1], v[0], 0.0 - v[2])  # 0.0 - z: no -0.0


def _opt(v: Vec3 | None) -> Vec3 | None:
    return None if v is None else enu_to_ned(v)


def _motion_to_ned(mo: MotionSpec) -> MotionSpec:
    return dataclasses.replace(
        mo,
        velocity=_opt(mo.velocity),
        stop_at=_opt(mo.stop_at),
        points=None if mo.points is None else tuple(enu_to_ned(p) for p in mo.points),
        center=_opt(mo.center),
        angular_speed=None if mo.angular_speed is None else -mo.angular_speed,  # about +Up -> about +Down
    )


def to_ned(m: Mission) -> Mission:
    """The same mission with every vector converted from ENU to NED (frame stays as the file's)."""
    veh = dataclasses.replace(m.vehicle, spawn=enu_to_ned(m.vehicle.spawn))
    tgt = TargetSpec(enu_to_ned(m.target.start), _motion_to_ned(m.target.motion))
    items = tuple(
        dataclasses.replace(it, position=enu_to_ned(it.position), velocity=_opt(it.velocity),
                            motion=None if it.motion is None else _motion_to_ned(it.motion))
        for it in m.obstacles.items
    )
    obstacles = dataclasses.replace(m.obstacles, items=items)
    arena = m.arena
    if arena is not None:
        a, b = enu_to_ned(arena.min), enu_to_ned(arena.max)
        arena = dataclasses.replace(arena, min=(min(a[0], b[0]), min(a[1], b[1]), min(a[2], b[2])),
                                    max=(max(a[0], b[0]), max(a[1], b[1]), max(a[2], b[2])))
    return dataclasses.replace(m, vehicle=veh, target=tgt, obstacles=obstacles, arena=arena)
