"""MAVLink mission items: their validation (PX4's rules for MISSION_ITEM_INT) and their execution in AUTO.MISSION. Pure.

`MissionItem` holds exactly the MISSION_ITEM_INT fields (same names, so the link builds one with
`MissionItem.from_fields(msg)` and a message back with `item.to_fields()`). x / y are latitude /
longitude in degE7 for every global frame (PX4 reads them so for frames 0 and 3 too when they come in
MISSION_ITEM_INT), z is the altitude in metres in the item's frame.

`validate_item` answers None (acceptable) or the MAV_MISSION_RESULT to send back. The rules:
- frames: GLOBAL 0, GLOBAL_RELATIVE_ALT 3, GLOBAL_INT 5, GLOBAL_RELATIVE_ALT_INT 6 for navigation items,
  MISSION 2 for DO_CHANGE_SPEED (and allowed for RTL, which has no position); LOCAL_NED and the others
  are UNSUPPORTED_FRAME, as in PX4.
- commands: NAV_WAYPOINT, NAV_LOITER_TIME, NAV_RETURN_TO_LAUNCH, NAV_LAND, NAV_TAKEOFF,
  DO_CHANGE_SPEED (MAVSDK mission_raw's own integration test interleaves it with waypoints) and
  DO_LAND_START (a marker: where MAV_CMD_DO_LAND_START jumps; flown as nothing); every other command
  is UNSUPPORTED.
- a float slot is never +-inf; NaN only where the spec or the clients use it for "default / unused"
  (yaw, MAVSDK's pass radius and DO_CHANGE_SPEED z, QGC's nulls in unused slots); a reserved slot is 0
  or NaN. The first bad slot in the order param1..4, x, y, z gives INVALID_PARAM1..7.
- latitude within +-90 deg, longitude within +-180 deg; (0, 0) means "here" for TAKEOFF and LAND and
  is refused for WAYPOINT / LOITER_TIME (a point 5000 km away is a client bug, not a plan).
- current and autocontinue are 0 or 1 (else INVALID).
- an altitude (z) is within +-ALT_LIMIT_M (else INVALID_PARAM7); `fence_result` then checks an item against
  the geofence about home (the link calls both through `MissionStore.item_check`).

`MissionRunner` flies an accepted mission, one `update(t_s, p_ned_m, landed)` per control step, and
says what to do in a `MissionStep`: the action (GOTO / TAKEOFF / LAND / RTL so the controller can run
its own takeoff / land / RTL logic, HOLD or IDLE at the end), the goal point NED, the items reached in
this step (for MISSION_ITEM_REACHED, in order) and the mission state (MISSION_CURRENT.mission_state).
Reached, as PX4 does it for multicopters: horizontal distance <= the acceptance radius (param2, or the
default NAV_ACC_RAD when 0) AND vertical distance <= the altitude acceptance (NAV_MC_ALT_RAD; by default
the same default radius), a cylinder rather than a sphere; then the hold time (param1) must pass, counted
from the first moment inside, as PX4's time_inside. Time is the caller's; there is no wall clock.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from types import MappingProxyType
from typing import Any

from fc.contracts.geometry import wrap_pi
from fc.contracts.mav import mav
from fc.contracts.types import Vec3
from fc.flight.geofence import FenceVerdict, Geofence

# (lat_deg, lon_deg, alt_amsl_m) -> NED [m] relative to the local origin (fc.mavlink.commands uses it too)
GeoToNed = Callable[[float, float, float], Vec3]


class MissionResult(enum.IntEnum):
    """MAV_MISSION_RESULT."""

    ACCEPTED = mav.MAV_MISSION_ACCEPTED
    ERROR = mav.MAV_MISSION_ERROR
    UNSUPPORTED_FRAME = mav.MAV_MISSION_UNSUPPORTED_FRAME
    UNSUPPORTED = mav.MAV_MISSION_UNSUPPORTED
    NO_SPACE = mav.MAV_MISSION_NO_SPACE
    INVALID = mav.MAV_MISSION_INVALID
    INVALID_PARAM1 = mav.MAV_MISSION_INVALID_PARAM1
    INVALID_PARAM2 = mav.MAV_MISSION_INVALID_PARAM2
    INVALID_PARAM3 = mav.MAV_MISSION_INVALID_PARAM3
    INVALID_PARAM4 = mav.MAV_MISSION_INVALID_PARAM4
    INVALID_PARAM5_X = mav.MAV_MISSION_INVALID_PARAM5_X
    INVALID_PARAM6_Y = mav.MAV_MISSION_INVALID_PARAM6_Y
    INVALID_PARAM7 = mav.MAV_MISSION_INVALID_PARAM7
    INVALID_SEQUENCE = mav.MAV_MISSION_INVALID_SEQUENCE
    DENIED = mav.MAV_MISSION_DENIED
    OPERATION_CANCELLED = mav.MAV_MISSION_OPERATION_CANCELLED


class MissionState(enum.IntEnum):
    """MISSION_STATE (MISSION_CURRENT.mission_state)."""

    UNKNOWN = mav.MISSION_STATE_UNKNOWN
    NO_MISSION = mav.MISSION_STATE_NO_MISSION
    NOT_STARTED = mav.MISSION_STATE_NOT_STARTED
    ACTIVE = mav.MISSION_STATE_ACTIVE
    PAUSED = mav.MISSION_STATE_PAUSED
    COMPLETE = mav.MISSION_STATE_COMPLETE


class MissionType(enum.IntEnum):
    """MAV_MISSION_TYPE."""

    MISSION = mav.MAV_MISSION_TYPE_MISSION
    FENCE = mav.MAV_MISSION_TYPE_FENCE
    RALLY = mav.MAV_MISSION_TYPE_RALLY
    ALL = mav.MAV_MISSION_TYPE_ALL


class Frame(enum.IntEnum):
    """The MAV_FRAME values a mission item may name."""

    GLOBAL = mav.MAV_FRAME_GLOBAL
    LOCAL_NED = mav.MAV_FRAME_LOCAL_NED
    MISSION = mav.MAV_FRAME_MISSION
    GLOBAL_RELATIVE_ALT = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT
    GLOBAL_INT = mav.MAV_FRAME_GLOBAL_INT
    GLOBAL_RELATIVE_ALT_INT = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT


class MissionCommand(enum.IntEnum):
    """The MAV_CMD values we fly in a mission."""

    NAV_WAYPOINT = mav.MAV_CMD_NAV_WAYPOINT
    NAV_LOITER_TIME = mav.MAV_CMD_NAV_LOITER_TIME
    NAV_RETURN_TO_LAUNCH = mav.MAV_CMD_NAV_RETURN_TO_LAUNCH
    NAV_LAND = mav.MAV_CMD_NAV_LAND
    NAV_TAKEOFF = mav.MAV_CMD_NAV_TAKEOFF
    DO_CHANGE_SPEED = mav.MAV_CMD_DO_CHANGE_SPEED
    DO_LAND_START = mav.MAV_CMD_DO_LAND_START


GLOBAL_FRAMES = frozenset({Frame.GLOBAL, Frame.GLOBAL_RELATIVE_ALT, Frame.GLOBAL_INT, Frame.GLOBAL_RELATIVE_ALT_INT})
RELATIVE_FRAMES = frozenset({Frame.GLOBAL_RELATIVE_ALT, Frame.GLOBAL_RELATIVE_ALT_INT})
TIME_EPS_S = 1e-9  # hold times compare with this slack: the caller's t_s is a sum of periods
LAT_E7_MAX = 900_000_000
LON_E7_MAX = 1_800_000_000
ALT_LIMIT_M = 20_000.0  # no altitude on the wire, AMSL or relative, lies farther from 0 [m] (MAVLink z, param 7)


@dataclass(frozen=True, slots=True, eq=False)
class MissionItem:
    """One MISSION_ITEM_INT, field for field (x, y degE7 in global frames; z [m] in the item's frame).

    Equality treats NaN as equal to NaN (MAVSDK's yaw is NaN), so an uploaded item equals its download.
    """

    seq: int
    frame: int
    command: int
    current: int = 0
    autocontinue: int = 1
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    mission_type: int = 0

    def _key(self) -> tuple[Any, ...]:
        return tuple("nan" if isinstance(v, float) and math.isnan(v) else v for v in self.to_fields().values())

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MissionItem):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def to_fields(self) -> dict[str, Any]:
        """The MISSION_ITEM_INT fields by name (without the target)."""
        return {name: getattr(self, name) for name in ITEM_FIELDS}

    @classmethod
    def from_fields(cls, obj: Any) -> MissionItem:
        """The item of anything with the MISSION_ITEM_INT attributes (a decoded pymavlink message)."""
        return cls(**{name: getattr(obj, name) for name in ITEM_FIELDS})


ITEM_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(MissionItem))


# ---------------------------------------------------------------------- validation
def _finite(v: float) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v)


def _nan(v: float) -> bool:
    return isinstance(v, float) and math.isnan(v)


def _any(v: float) -> bool:
    """Unused or ignored slot: a finite number or NaN, never inf."""
    return _finite(v) or _nan(v)


def _nonneg(v: float) -> bool:
    return _finite(v) and v >= 0.0


def _alt(v: float) -> bool:
    """An altitude [m]: finite and within +-ALT_LIMIT_M."""
    return _finite(v) and -ALT_LIMIT_M <= v <= ALT_LIMIT_M


def _alt_or_nan(v: float) -> bool:
    """An altitude, or NaN for "the ground here" (NAV_LAND)."""
    return _nan(v) or _alt(v)


def _reserved(v: float) -> bool:
    return _nan(v) or v == 0.0


def _land_mode(v: float) -> bool:
    """NAV_LAND param2 (precision landing): off or opportunistic; 'required' we cannot honour."""
    return _nan(v) or v in (0.0, 1.0)


def _speed_type(v: float) -> bool:
    return v in (0.0, 1.0, 2.0, 3.0)


def _speed(v: float) -> bool:
    return _finite(v) and (v >= 0.0 or v in (-1.0, -2.0))  # -1 no change, -2 back to the default


Check = Callable[[float], bool]


@dataclass(frozen=True, slots=True)
class _Spec:
    """What one command accepts: frames, param1..4 checks, the position rule and the z check."""

    frames: frozenset[int]
    params: tuple[Check, Check, Check, Check]
    position: str  # "required", "optional" (0, 0 = here), "ignored", "zero" (x = y = 0)
    z: Check


_SPECS = MappingProxyType({
    MissionCommand.NAV_WAYPOINT: _Spec(GLOBAL_FRAMES, (_nonneg, _nonneg, _any, _any), "required", _alt),
    MissionCommand.NAV_LOITER_TIME: _Spec(GLOBAL_FRAMES, (_nonneg, _any, _any, _any), "required", _alt),
    MissionCommand.NAV_RETURN_TO_LAUNCH: _Spec(GLOBAL_FRAMES | {Frame.MISSION},
                                               (_reserved, _reserved, _reserved, _reserved), "ignored", _any),
    MissionCommand.NAV_LAND: _Spec(GLOBAL_FRAMES, (_any, _land_mode, _reserved, _any), "optional", _alt_or_nan),
    MissionCommand.NAV_TAKEOFF: _Spec(GLOBAL_FRAMES, (_any, _reserved, _any, _any), "optional", _alt),
    MissionCommand.DO_CHANGE_SPEED: _Spec(frozenset({Frame.MISSION}), (_speed_type, _speed, _any, _any), "zero",
                                          _reserved),
    # params 5, 6 name the landing for fixed wings choosing among several; a multicopter takes the first marker
    MissionCommand.DO_LAND_START: _Spec(GLOBAL_FRAMES | {Frame.MISSION}, (_reserved, _reserved, _reserved, _reserved),
                                        "optional", _any),
})
_KNOWN_FRAMES = frozenset(GLOBAL_FRAMES | {Frame.MISSION})
_PARAM_RESULTS = (MissionResult.INVALID_PARAM1, MissionResult.INVALID_PARAM2, MissionResult.INVALID_PARAM3,
                  MissionResult.INVALID_PARAM4)


def _coord(v: Any, limit: int) -> bool:
    """A degE7 coordinate: an integer (an integral float is tolerated) within +-limit."""
    if isinstance(v, bool):
        return False
    if isinstance(v, float):
        if not (math.isfinite(v) and v == int(v)):
            return False
    elif not isinstance(v, int):
        return False
    return -limit <= v <= limit


def validate_item(item: MissionItem) -> MissionResult | None:
    """None if we can fly `item`, else the MAV_MISSION_RESULT for the MISSION_ACK (see the module doc)."""
    if item.frame not in _KNOWN_FRAMES:
        return MissionResult.UNSUPPORTED_FRAME
    spec = _SPECS.get(item.command)
    if spec is None:
        return MissionResult.UNSUPPORTED
    if item.frame not in spec.frames:
        return MissionResult.UNSUPPORTED_FRAME
    if item.current not in (0, 1) or item.autocontinue not in (0, 1):
        return MissionResult.INVALID
    for check, value, result in zip(spec.params, (item.param1, item.param2, item.param3, item.param4),
                                    _PARAM_RESULTS):
        if not check(value):
            return result
    if spec.position == "zero":
        if item.x != 0:
            return MissionResult.INVALID_PARAM5_X
        if item.y != 0:
            return MissionResult.INVALID_PARAM6_Y
    elif spec.position != "ignored":
        if not _coord(item.x, LAT_E7_MAX):
            return MissionResult.INVALID_PARAM5_X
        if not _coord(item.y, LON_E7_MAX):
            return MissionResult.INVALID_PARAM6_Y
        if spec.position == "required" and item.x == 0 and item.y == 0:
            return MissionResult.INVALID_PARAM5_X
    if not spec.z(item.z):
        return MissionResult.INVALID_PARAM7
    return None


_POSITIONED = frozenset({MissionCommand.NAV_WAYPOINT, MissionCommand.NAV_LOITER_TIME, MissionCommand.NAV_TAKEOFF,
                         MissionCommand.NAV_LAND})


def fence_result(item: MissionItem, fence: Geofence, home_ned_m: Vec3, geo_to_ned: GeoToNed) -> MissionResult | None:
    """None if a valid item's altitude and position lie inside the geofence and the physical limits about home,
    else INVALID_PARAM7 (the altitude), INVALID_PARAM6_Y (the fence box's East) or INVALID_PARAM5_X."""
    if item.command not in _POSITIONED or item.frame not in GLOBAL_FRAMES:
        return None
    home_alt = geo_to_ned(0.0, 0.0, 0.0)[2] - home_ned_m[2]  # flat tangent plane: NED z = origin alt - alt
    z = item.z
    has_alt = math.isfinite(z)
    alt = (z + home_alt if item.frame in RELATIVE_FRAMES else z) if has_alt else home_alt
    if has_alt:
        z_ned = geo_to_ned(item.x * 1e-7, item.y * 1e-7, alt)[2]
        if not fence.inside((home_ned_m[0], home_ned_m[1], z_ned), home_ned_m):
            return MissionResult.INVALID_PARAM7
    if item.x == 0 and item.y == 0:
        return None  # here: no horizontal position of its own
    p = geo_to_ned(item.x * 1e-7, item.y * 1e-7, alt)
    verdict = fence.check((p[0], p[1], p[2] if has_alt else home_ned_m[2]), home_ned_m)
    if verdict is FenceVerdict.INSIDE:
        return None
    return MissionResult.INVALID_PARAM6_Y if verdict is FenceVerdict.BOX_EAST else MissionResult.INVALID_PARAM5_X


def validate_mission(items: Sequence[MissionItem]) -> None:
    """Raise ValueError unless `items` is a complete accepted mission (seq 0..n-1, every item valid)."""
    for i, item in enumerate(items):
        if item.seq != i:
            raise ValueError(f"mission item {i} has seq {item.seq}")
        result = validate_item(item)
        if result is not None:
            raise ValueError(f"mission item {i} is invalid: {result.name}")


# ---------------------------------------------------------------------- execution
class NavAction(enum.Enum):
    """What the runner asks of the controller in this step."""

    IDLE = "idle"  # nothing to fly: no mission, or it ended on the ground (after LAND / RTL)
    GOTO = "goto"  # fly to p_ned_m and stay there
    TAKEOFF = "takeoff"  # climb to p_ned_m (the controller's takeoff logic: arm state, ground idle)
    LAND = "land"  # land at p_ned_m's horizontal position; p_ned_m[2] is the ground the item names
    RTL = "rtl"  # return to launch and land (the controller's RTL logic); p_ned_m is None
    HOLD = "hold"  # the mission is over (or waits: autocontinue 0): hold at p_ned_m


@dataclass(frozen=True, slots=True)
class MissionStep:
    """The runner's answer for one control step."""

    seq: int  # the current item (MISSION_CURRENT.seq); the last item once complete
    state: MissionState  # NO_MISSION, ACTIVE or COMPLETE
    action: NavAction
    p_ned_m: Vec3 | None = None  # the goal point NED [m] (None for IDLE and RTL)
    yaw_rad: float | None = None  # the item's yaw (param4, deg on the wire); None = keep the controller's
    speed_m_s: float | None = None  # horizontal speed from DO_CHANGE_SPEED; None = the controller's default
    reached: tuple[int, ...] = ()  # items reached in this step, in order (one MISSION_ITEM_REACHED each)

    @property
    def finished(self) -> bool:
        return self.state is MissionState.COMPLETE


_LAND_LIKE = (MissionCommand.NAV_LAND, MissionCommand.NAV_RETURN_TO_LAUNCH)
_NO_POINT = (MissionCommand.NAV_RETURN_TO_LAUNCH, MissionCommand.DO_LAND_START)  # nowhere to fly to


def land_start_seq(items: Sequence[MissionItem]) -> int | None:
    """The first DO_LAND_START marker's seq (where MAV_CMD_DO_LAND_START sends the mission), or None."""
    return next((it.seq for it in items if it.command == MissionCommand.DO_LAND_START), None)


class MissionRunner:
    """Executes an accepted mission, item by item, on the caller's clock and position.

    items: a complete mission (checked: seq 0..n-1 and `validate_item`; ValueError otherwise).
    home_alt_amsl_m: altitude AMSL of home; relative-altitude frames add it to z.
    geo_to_ned: (lat_deg, lon_deg, alt_amsl_m) -> NED [m] of the local origin.
    default_acceptance_m: NAV_ACC_RAD, used when an item's acceptance radius (param2) is 0.
    alt_acceptance_m: NAV_MC_ALT_RAD, the vertical acceptance (default: default_acceptance_m).
    Items without a horizontal position (x = y = 0) take their altitude through geo_to_ned at the
    mission's first coordinate (exact on fc.contracts.geometry's flat tangent plane).
    """

    def __init__(self, items: Sequence[MissionItem], home_alt_amsl_m: float, geo_to_ned: GeoToNed,
                 default_acceptance_m: float, *, alt_acceptance_m: float | None = None):
        validate_mission(items)
        if not (math.isfinite(home_alt_amsl_m) and math.isfinite(default_acceptance_m) and default_acceptance_m > 0):
            raise ValueError("home altitude and default acceptance radius must be finite, the radius > 0")
        self._items = tuple(items)
        self._home_alt = home_alt_amsl_m
        self._geo = geo_to_ned
        self._r_default = default_acceptance_m
        self._r_alt = default_acceptance_m if alt_acceptance_m is None else alt_acceptance_m
        ref = next(((it.x * 1e-7, it.y * 1e-7) for it in self._items
                    if it.frame in GLOBAL_FRAMES and it.command not in _NO_POINT and (it.x or it.y)), (0.0, 0.0))
        self._ref = ref
        self._home_z = geo_to_ned(ref[0], ref[1], home_alt_amsl_m)[2]
        self._points = tuple(self._point(it) for it in self._items)
        self._cur = 0
        self._active = False
        self._origin: Vec3 = (0.0, 0.0, 0.0)
        self._entered_s: float | None = None
        self._descending = False
        self._finished = False
        self._waiting = False
        self._started = False
        self._speed: float | None = None
        self._end: tuple[NavAction, Vec3 | None] = (NavAction.IDLE, None)

    # ------------------------------------------------------------------ geometry of the items
    def _alt_amsl(self, item: MissionItem) -> float | None:
        if not math.isfinite(item.z):
            return None
        return item.z + self._home_alt if item.frame in RELATIVE_FRAMES else item.z

    def _point(self, item: MissionItem) -> tuple[Vec3 | None, float | None]:
        """(NED point or None without a horizontal position, NED z of the item's altitude or None)."""
        if item.frame not in GLOBAL_FRAMES or item.command in _NO_POINT:
            return None, None
        alt = self._alt_amsl(item)
        if item.x == 0 and item.y == 0:
            return None, (None if alt is None else self._geo(self._ref[0], self._ref[1], alt)[2])
        p = self._geo(item.x * 1e-7, item.y * 1e-7, self._home_alt if alt is None else alt)
        return p, (None if alt is None else p[2])

    # ------------------------------------------------------------------ state
    @property
    def items(self) -> tuple[MissionItem, ...]:
        return self._items

    @property
    def current_seq(self) -> int:
        return self._cur

    def point(self, seq: int) -> Vec3 | None:
        """The NED point [m] of item `seq`; None for items without a horizontal position (x = y = 0, RTL, DO)."""
        return self._points[seq][0]

    @property
    def finished(self) -> bool:
        return self._finished

    @property
    def started(self) -> bool:
        """Some item has been reached (PX4 reports PAUSED rather than NOT_STARTED outside the mode)."""
        return self._started

    @property
    def waiting(self) -> bool:
        """An item with autocontinue 0 was reached: holding until `set_current`."""
        return self._waiting

    @property
    def state(self) -> MissionState:
        if not self._items:
            return MissionState.NO_MISSION
        return MissionState.COMPLETE if self._finished else MissionState.ACTIVE

    def set_current(self, seq: int) -> bool:
        """Make item `seq` the current one (MISSION_SET_CURRENT); also restarts a finished mission."""
        if not (0 <= seq < len(self._items)):
            return False
        self._cur = seq
        self._active = False
        self._finished = False
        self._waiting = False
        return True

    # ------------------------------------------------------------------ one step
    def update(self, t_s: float, p_ned_m: Vec3, landed: bool) -> MissionStep:
        """Advance on the vehicle's time [s], position NED [m] and landed flag; see MissionStep."""
        reached: list[int] = []
        for _ in range(len(self._items) + 1):
            if not self._items:
                return MissionStep(0, MissionState.NO_MISSION, NavAction.IDLE)
            if self._finished or self._waiting:
                return self._end_step(tuple(reached))
            i = self._cur
            item = self._items[i]
            if not self._active:
                self._activate(p_ned_m)
            step, done = self._evaluate(item, i, t_s, p_ned_m, landed)
            if not done:
                assert step is not None
                return MissionStep(i, MissionState.ACTIVE, step[0], step[1], self._yaw(item), self._speed,
                                   tuple(reached))
            reached.append(i)
            self._started = True
            if item.command in _LAND_LIKE:
                self._end = (NavAction.IDLE, None)
            elif step is not None:
                self._end = (NavAction.HOLD, step[1])
            elif self._end[0] is NavAction.IDLE and not landed:
                self._end = (NavAction.HOLD, p_ned_m)
            if not item.autocontinue:
                self._waiting = True
            elif i + 1 >= len(self._items):
                self._finished = True
            else:
                self._cur = i + 1
                self._active = False
        return self._end_step(tuple(reached))  # not reached: every pass advances or returns

    def _end_step(self, reached: tuple[int, ...]) -> MissionStep:
        state = MissionState.COMPLETE if self._finished else MissionState.ACTIVE
        action, p = self._end
        return MissionStep(self._cur, state, action, p, None, self._speed, reached)

    def _activate(self, p: Vec3) -> None:
        self._active = True
        self._origin = p
        self._entered_s = None
        self._descending = False

    def _yaw(self, item: MissionItem) -> float | None:
        if item.command in (MissionCommand.NAV_WAYPOINT, MissionCommand.NAV_TAKEOFF, MissionCommand.NAV_LAND):
            if math.isfinite(item.param4):
                return wrap_pi(math.radians(item.param4))
        return None

    def _inside(self, p: Vec3, tgt: Vec3, r_h: float) -> bool:
        return math.hypot(p[0] - tgt[0], p[1] - tgt[1]) <= r_h and abs(p[2] - tgt[2]) <= self._r_alt

    def _evaluate(self, item: MissionItem, i: int, t: float, p: Vec3,
                  landed: bool) -> tuple[tuple[NavAction, Vec3 | None] | None, bool]:
        """((action, goal) or None for an instant item, done)."""
        cmd = item.command
        point, alt_z = self._points[i]
        if cmd == MissionCommand.DO_CHANGE_SPEED:
            if item.param1 in (0.0, 1.0):  # air / ground speed: the horizontal speed of a multicopter
                if item.param2 >= 0.0:
                    self._speed = item.param2
                elif item.param2 == -2.0:
                    self._speed = None
            return None, True
        if cmd == MissionCommand.DO_LAND_START:  # a marker only
            return None, True
        if cmd in (MissionCommand.NAV_WAYPOINT, MissionCommand.NAV_LOITER_TIME):
            assert point is not None
            r_h = item.param2 if cmd == MissionCommand.NAV_WAYPOINT and item.param2 > 0.0 else self._r_default
            if self._entered_s is None and self._inside(p, point, r_h):
                self._entered_s = t
            done = self._entered_s is not None and t - self._entered_s >= item.param1 - TIME_EPS_S
            return (NavAction.GOTO, point), done
        if cmd == MissionCommand.NAV_TAKEOFF:
            assert alt_z is not None
            xy = (self._origin[0], self._origin[1]) if point is None else (point[0], point[1])
            tgt = (xy[0], xy[1], alt_z)
            return (NavAction.TAKEOFF, tgt), (not landed and abs(p[2] - alt_z) <= self._r_alt)
        if cmd == MissionCommand.NAV_LAND:
            xy = (self._origin[0], self._origin[1]) if point is None else (point[0], point[1])
            ground = self._home_z if alt_z is None else alt_z
            if landed:
                return (NavAction.LAND, (xy[0], xy[1], ground)), True
            if not self._descending and math.hypot(p[0] - xy[0], p[1] - xy[1]) > self._r_default:
                return (NavAction.GOTO, (xy[0], xy[1], self._origin[2])), False  # approach at altitude first
            self._descending = True
            return (NavAction.LAND, (xy[0], xy[1], ground)), False
        # NAV_RETURN_TO_LAUNCH: the controller's RTL; reached on the ground
        return (NavAction.RTL, None), landed
