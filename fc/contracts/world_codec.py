"""Zenoh world stream codec (interfaces.md 5): keys, strict JSON decode into typed messages, WorldBuffer. Pure.

`decode_target` / `decode_obstacles` never raise on any input: they return a message or a `Drop` class; the
wire format, the checks in order, the stream rules and the ground-station names are in fc/contracts/README.md
("World stream codec").
"""

from __future__ import annotations

import enum
import json
import logging
import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

from fc.contracts.strict_json import NonFiniteError, strict_loads
from fc.contracts.types import Obstacle, Vec3, WorldSnapshot

log = logging.getLogger(__name__)

MAX_PAYLOAD_BYTES = 65536  # interfaces.md 5: "> 64 KiB" is oversize
MAX_OBSTACLES = 1000  # the planner's benchmarked worst case; more is TOO_MANY_OBSTACLES (64 KiB holds ~1100)
MAX_ID_CHARS = 64
MAX_SEQ = 2**63 - 1
MAX_ABS_T_S = 1e9
MAX_ABS_POSITION_M = 1e6
MAX_ABS_SPEED_M_S = 1e3
MAX_RADIUS_M = 50.0  # beyond this a sphere is not an obstacle a quadrotor flies round: bad data (RADIUS)
TARGET_ID = "target"
DEFAULT_STALE_AFTER_S = 1.0
RESTART_RUN = 25  # this many rejected samples in order among themselves (0.5 s at 50 Hz): a restarted publisher
CLOCK_EPS_S = 1e-9  # clock differences are rounded floats: "1 s old" on a 2 ms grid must not depend on the digits

_VEC_DECIMALS = 4  # 0.1 mm, 0.1 mm/s
_T_DECIMALS = 6  # 1 us

_TARGET_KEYS = frozenset({"seq", "t", "id", "p_ned_m", "v_ned_m_s"})
_OBSTACLES_KEYS = frozenset({"seq", "t", "obstacles"})
_OBSTACLE_KEYS = frozenset({"id", "p_ned_m", "v_ned_m_s", "radius_m"})


def target_key(vehicle: int) -> str:
    """Key of the target stream of vehicle `vehicle` (its MAVLink system id)."""
    return f"quadsitl/v{_vehicle(vehicle)}/world/target"


def obstacles_key(vehicle: int) -> str:
    """Key of the obstacle stream of vehicle `vehicle`."""
    return f"quadsitl/v{_vehicle(vehicle)}/world/obstacles"


def alive_key(vehicle: int) -> str:
    """Key of the liveliness token the gcs holds while it streams to vehicle `vehicle`."""
    return f"quadsitl/v{_vehicle(vehicle)}/gcs/alive"


def _vehicle(vehicle: int) -> int:
    if type(vehicle) is not int or not 1 <= vehicle <= 255:
        raise ValueError(f"vehicle must be a MAVLink system id in 1..255, not {vehicle!r}")
    return vehicle


class Drop(enum.Enum):
    """Why a world payload was dropped (the keys of `WorldBuffer.drops` are the values)."""

    OVERSIZE = "oversize"
    NOT_JSON = "not_json"
    NON_FINITE = "non_finite"
    WRONG_TYPE = "wrong_type"
    STALE = "stale"
    NON_INCREASING_SEQ = "non_increasing_seq"
    TOO_MANY_OBSTACLES = "too_many_obstacles"  # more than MAX_OBSTACLES in one set
    RADIUS = "radius"  # an obstacle radius outside [0, MAX_RADIUS_M]
    SUPERSEDED = "superseded"  # replaced by a newer sample before the decode budget reached it (latest wins)


class TargetMsg(NamedTuple):
    """A decoded target payload."""

    seq: int
    t_s: float  # publisher's mission clock [s]
    target: Obstacle


class ObstaclesMsg(NamedTuple):
    """A decoded obstacle payload."""

    seq: int
    t_s: float  # publisher's mission clock [s]
    obstacles: tuple[Obstacle, ...]


# --------------------------------------------------------------------------------------------------
# Encoding (publisher side)
# --------------------------------------------------------------------------------------------------


def _q(v: Vec3) -> list[float]:
    return [round(float(v[0]), _VEC_DECIMALS), round(float(v[1]), _VEC_DECIMALS), round(float(v[2]), _VEC_DECIMALS)]


def _dump(obj: dict[str, Any], max_bytes: int) -> bytes:
    data = json.dumps(obj, separators=(",", ":"), allow_nan=False, ensure_ascii=False).encode("utf-8")
    if len(data) > max_bytes:
        raise ValueError(f"world payload of {len(data)} bytes is over the {max_bytes}-byte limit")
    return data


def encode_target(seq: int, t_s: float, target: Obstacle, *, max_bytes: int = MAX_PAYLOAD_BYTES) -> bytes:
    """The target payload (its id on the wire is always "target"). Raises ValueError on non-finite input."""
    return _dump({"seq": int(seq), "t": round(float(t_s), _T_DECIMALS), "id": TARGET_ID,
                  "p_ned_m": _q(target.p_ned_m), "v_ned_m_s": _q(target.v_ned_m_s)}, max_bytes)


def encode_obstacles(seq: int, t_s: float, obstacles: Sequence[Obstacle], *,
                     max_bytes: int = MAX_PAYLOAD_BYTES) -> bytes:
    """The obstacle payload. Raises ValueError on non-finite input or when it would exceed `max_bytes`."""
    items = [{"id": o.id, "p_ned_m": _q(o.p_ned_m), "v_ned_m_s": _q(o.v_ned_m_s),
              "radius_m": round(float(o.radius_m), _VEC_DECIMALS)} for o in obstacles]
    return _dump({"seq": int(seq), "t": round(float(t_s), _T_DECIMALS), "obstacles": items}, max_bytes)


# --------------------------------------------------------------------------------------------------
# Decoding (fc side): never raises
# --------------------------------------------------------------------------------------------------


class _Reject(Exception):  # noqa: N818 (internal control flow, carries the drop class)
    def __init__(self, drop: Drop) -> None:
        super().__init__(drop.value)
        self.drop = drop


def _parse(payload: bytes, max_bytes: int) -> dict[str, Any]:
    """Size check, strict UTF-8, JSON with the traps closed; the top level must be an object."""
    if not isinstance(payload, (bytes, bytearray, memoryview)):
        raise _Reject(Drop.WRONG_TYPE)
    if len(payload) > max_bytes:
        raise _Reject(Drop.OVERSIZE)
    try:
        obj = strict_loads(bytes(payload).decode("utf-8"))
    except NonFiniteError:
        raise _Reject(Drop.NON_FINITE) from None
    except (ValueError, RecursionError):  # JSONDecodeError, duplicate keys, UnicodeDecodeError, the int-digits limit
        raise _Reject(Drop.NOT_JSON) from None
    if type(obj) is not dict:
        raise _Reject(Drop.WRONG_TYPE)
    return obj


def _number(x: Any, bound: float) -> float:
    """A JSON number (int or float, never bool) within +-bound, as float."""
    tx = type(x)
    if tx is float:
        if -bound <= x <= bound:
            return x
        raise _Reject(Drop.WRONG_TYPE if math.isfinite(x) else Drop.NON_FINITE)
    if tx is int and -bound <= x <= bound:
        return float(x)
    raise _Reject(Drop.WRONG_TYPE)


def _vec3(v: Any, bound: float) -> Vec3:
    """A list of exactly 3 numbers within +-bound, as a float tuple (fast path: 3 floats, the encoders' output)."""
    if type(v) is not list or len(v) != 3:
        raise _Reject(Drop.WRONG_TYPE)
    x, y, z = v
    if (type(x) is float and type(y) is float and type(z) is float
            and -bound <= x <= bound and -bound <= y <= bound and -bound <= z <= bound):
        return (x, y, z)
    return (_number(x, bound), _number(y, bound), _number(z, bound))


def _header(obj: dict[str, Any]) -> tuple[int, float]:
    seq = obj["seq"]
    if type(seq) is not int or not 0 <= seq <= MAX_SEQ:
        raise _Reject(Drop.WRONG_TYPE)
    return seq, _number(obj["t"], MAX_ABS_T_S)


def decode_target(payload: bytes, *, max_bytes: int = MAX_PAYLOAD_BYTES) -> TargetMsg | Drop:
    """Decode a target payload; a `Drop` class for anything that is not exactly the schema. Never raises.

    `max_bytes` is the contract's 64 KiB; change it only to benchmark.
    """
    try:
        obj = _parse(payload, max_bytes)
        if obj.keys() != _TARGET_KEYS:
            raise _Reject(Drop.WRONG_TYPE)
        seq, t_s = _header(obj)
        if obj["id"] != TARGET_ID:
            raise _Reject(Drop.WRONG_TYPE)
        target = Obstacle(TARGET_ID, _vec3(obj["p_ned_m"], MAX_ABS_POSITION_M),
                          _vec3(obj["v_ned_m_s"], MAX_ABS_SPEED_M_S), 0.0)
    except _Reject as rej:
        return rej.drop
    return TargetMsg(seq, t_s, target)


def decode_obstacles(payload: bytes, *, max_bytes: int = MAX_PAYLOAD_BYTES) -> ObstaclesMsg | Drop:
    """Decode an obstacle payload; a `Drop` class for anything that is not exactly the schema. Never raises.

    `max_bytes` is the contract's 64 KiB; change it only to benchmark.
    """
    try:
        obj = _parse(payload, max_bytes)
        if obj.keys() != _OBSTACLES_KEYS:
            raise _Reject(Drop.WRONG_TYPE)
        seq, t_s = _header(obj)
        items = obj["obstacles"]
        if type(items) is not list:
            raise _Reject(Drop.WRONG_TYPE)
        if len(items) > MAX_OBSTACLES:
            raise _Reject(Drop.TOO_MANY_OBSTACLES)
        keys, id_max, r_max = _OBSTACLE_KEYS, MAX_ID_CHARS, MAX_RADIUS_M
        pos_max, speed_max = MAX_ABS_POSITION_M, MAX_ABS_SPEED_M_S
        out = []
        ids = set()
        for o in items:
            if type(o) is not dict or o.keys() != keys:
                raise _Reject(Drop.WRONG_TYPE)
            oid, r = o["id"], o["radius_m"]
            if type(oid) is not str or not 0 < len(oid) <= id_max or not oid.isprintable() or oid in ids:
                raise _Reject(Drop.WRONG_TYPE)
            ids.add(oid)
            if type(r) is not float or not 0.0 <= r <= r_max:
                r = _number(r, MAX_ABS_POSITION_M)
                if not 0.0 <= r <= r_max:
                    raise _Reject(Drop.RADIUS)
            out.append(Obstacle(oid, _vec3(o["p_ned_m"], pos_max), _vec3(o["v_ned_m_s"], speed_max), r))
    except _Reject as rej:
        return rej.drop
    return ObstaclesMsg(seq, t_s, tuple(out))


# --------------------------------------------------------------------------------------------------
# DecodeBudget: what a stream may cost the control loop
# --------------------------------------------------------------------------------------------------

# Payload bytes per second of fc time a stream may decode. A mission's 6 obstacles at 50 Hz are ~30 KB/s, its
# target ~8 KB/s; a flood of 64 KiB sets decodes one set per 0.5 s (then per 2 s for the target) instead of one
# per control step. Each saves up to MAX_PAYLOAD_BYTES, so a sample after a quiet spell is decoded at once.
OBSTACLES_BUDGET_BYTES_PER_S = 131072.0
TARGET_BUDGET_BYTES_PER_S = 32768.0


class DecodeBudget:
    """A token bucket of payload bytes on the fc's clock: `rate_bytes_per_s`, at most `capacity_bytes` saved up
    (full at the start). Deterministic: what it allows depends only on the sequence of `refill` times and sizes."""

    __slots__ = ("_t_s", "capacity_bytes", "rate_bytes_per_s", "tokens")

    def __init__(self, rate_bytes_per_s: float, capacity_bytes: int = MAX_PAYLOAD_BYTES) -> None:
        if not (math.isfinite(rate_bytes_per_s) and rate_bytes_per_s > 0.0 and capacity_bytes > 0):
            raise ValueError(f"a decode budget needs a finite rate > 0 and a capacity > 0, not "
                             f"{rate_bytes_per_s!r}, {capacity_bytes!r}")
        self.rate_bytes_per_s = float(rate_bytes_per_s)
        self.capacity_bytes = float(capacity_bytes)
        self.tokens = self.capacity_bytes
        self._t_s: float | None = None

    def refill(self, now_s: float) -> None:
        """Add what the time since the last refill earned (a clock going back earns nothing and restarts there)."""
        t = self._t_s
        if t is not None and now_s > t:
            tokens = self.tokens + (now_s - t) * self.rate_bytes_per_s
            self.tokens = tokens if tokens < self.capacity_bytes else self.capacity_bytes
        self._t_s = now_s

    def take(self, n_bytes: int) -> bool:
        """Spend `n_bytes` if saved up (True), else nothing (False: wait)."""
        if n_bytes <= self.tokens:
            self.tokens -= n_bytes
            return True
        return False


# --------------------------------------------------------------------------------------------------
# WorldBuffer: last good world, sequence and staleness rules
# --------------------------------------------------------------------------------------------------


class _Stream:
    """One stream's state: last accepted seq and t (kept across expiry), the held item and its rx stamp."""

    __slots__ = ("accepted", "cleared", "expired", "item", "last_seq", "last_t", "run", "run_seq", "run_t", "rx_s",
                 "t_s")

    def __init__(self) -> None:
        self.last_seq = -1
        self.last_t = -math.inf
        self.run = 0  # consecutive rejected samples that are increasing among themselves (a restarted publisher?)
        self.run_seq = -1
        self.run_t = -math.inf
        self.item: Any = None
        self.t_s = 0.0
        self.rx_s = 0.0
        self.accepted = 0
        self.expired = 0
        self.cleared = 0


class WorldBuffer:
    """The last good target and obstacle set, with the seq and staleness rules of interfaces.md 5."""

    def __init__(self, stale_after_s: float = DEFAULT_STALE_AFTER_S) -> None:
        if not (math.isfinite(stale_after_s) and stale_after_s > 0.0):
            raise ValueError(f"stale_after_s must be finite and > 0, not {stale_after_s!r}")
        self.stale_after_s = float(stale_after_s)
        self.drops: dict[str, int] = {d.value: 0 for d in Drop}
        self.seq_gaps = 0
        self.restarts = 0  # streams taken as a restarted publisher without its liveliness PUT (RESTART_RUN)
        self._target = _Stream()
        self._obstacles = _Stream()
        self._snap: WorldSnapshot | None = None  # the last snapshot, reused until an offer or an expiry

    def record_drop(self, drop: Drop) -> None:
        """Count a payload dropped before it reached the buffer (a decode failure)."""
        self.drops[drop.value] += 1

    def _offer(self, s: _Stream, seq: int, t_s: float, item: Any, now_s: float) -> Drop | None:
        drop: Drop | None = None
        if seq <= s.last_seq:
            drop = Drop.NON_INCREASING_SEQ
        elif t_s < s.last_t:
            drop = Drop.STALE
        if drop is not None:  # a publisher restarted without its token PUT reaching us looks like this, steadily
            s.run = s.run + 1 if seq > s.run_seq and t_s >= s.run_t else 1
            s.run_seq, s.run_t = seq, t_s
            if s.run >= RESTART_RUN:
                self.restarts += 1
                log.warning("world stream: %d consecutive samples behind the last accepted one, in order among "
                            "themselves: taken as a restarted publisher", s.run)
                s.last_seq, s.last_t = -1, -math.inf
                drop = None
        if drop is None:
            s.run = 0
            if s.last_seq >= 0:
                self.seq_gaps += seq - s.last_seq - 1
            s.last_seq, s.last_t = seq, t_s
            s.item, s.t_s, s.rx_s = item, t_s, now_s
            s.accepted += 1
            self._snap = None
            return None
        self.drops[drop.value] += 1
        return drop

    def offer_target(self, msg: TargetMsg, now_s: float) -> Drop | None:
        """Accept a decoded target received at `now_s` (fc clock); the drop class if it breaks a stream rule."""
        return self._offer(self._target, msg.seq, msg.t_s, msg.target, now_s)

    def offer_obstacles(self, msg: ObstaclesMsg, now_s: float) -> Drop | None:
        """Accept a decoded obstacle set received at `now_s` (fc clock); the drop class if it breaks a rule."""
        return self._offer(self._obstacles, msg.seq, msg.t_s, msg.obstacles, now_s)

    def reset_sequence(self) -> None:
        """Forget the last seq and t of both streams (a new publisher); the held world stays until stale."""
        for s in (self._target, self._obstacles):
            s.last_seq, s.last_t = -1, -math.inf

    def clear_target(self) -> bool:
        """Drop the held target now (its publisher is gone); True if one was held. Obstacles stay until stale."""
        s = self._target
        if s.item is None:
            return False
        s.item = None
        s.cleared += 1
        self._snap = None
        return True

    def _fresh(self, s: _Stream, now_s: float) -> bool:
        if s.item is None:
            return False
        if now_s - s.rx_s <= self.stale_after_s + CLOCK_EPS_S:
            return True
        s.item = None
        self._snap = None
        s.expired += 1
        self.drops[Drop.STALE.value] += 1
        return False

    def snapshot(self, now_s: float) -> WorldSnapshot | None:
        """The world at fc time `now_s`: the fresh parts only; None when neither stream is fresh.

        `t_s` is the publisher's mission time of the newest fresh part. Stale parts are removed (and
        counted as STALE once): target None, obstacles (). The same object is returned while nothing changed.
        """
        tgt_ok = self._fresh(self._target, now_s)
        obs_ok = self._fresh(self._obstacles, now_s)
        if not (tgt_ok or obs_ok):
            return None
        if self._snap is None:
            t, o = self._target, self._obstacles
            if tgt_ok and obs_ok:
                self._snap = WorldSnapshot(max(t.t_s, o.t_s), t.item, o.item)
            elif tgt_ok:
                self._snap = WorldSnapshot(t.t_s, t.item)
            else:
                self._snap = WorldSnapshot(o.t_s, None, o.item)
        return self._snap

    def counters(self) -> dict[str, int]:
        """Every drop class, accepted / expired / cleared counts per stream, sequence gaps, held items (0/1).

        `*_held` is as of the last `snapshot()` (an item past its time is removed by the next snapshot).
        """
        t, o = self._target, self._obstacles
        return {**self.drops,
                "target_accepted": t.accepted, "obstacles_accepted": o.accepted,
                "target_expired": t.expired, "obstacles_expired": o.expired, "target_cleared": t.cleared,
                "seq_gaps": self.seq_gaps, "restarts": self.restarts, "target_held": int(t.item is not None),
                "obstacles_held": int(o.item is not None)}


# --------------------------------------------------------------------------------------------------
# Ground-station view of the counters (NAMED_VALUE_INT names, STATUSTEXT)
# --------------------------------------------------------------------------------------------------

DROP_NAMES: dict[Drop, str] = {
    Drop.OVERSIZE: "WD_OVRSIZE",
    Drop.NOT_JSON: "WD_NOTJSON",
    Drop.NON_FINITE: "WD_NONFIN",
    Drop.WRONG_TYPE: "WD_TYPE",
    Drop.STALE: "WD_STALE",
    Drop.NON_INCREASING_SEQ: "WD_SEQ",
    Drop.TOO_MANY_OBSTACLES: "WD_MANY",
    Drop.RADIUS: "WD_RADIUS",
    Drop.SUPERSEDED: "WD_SUPERS",
}
TOTAL_NAME = "WD_TOTAL"
OK_NAME = "WORLD_OK"
OK_GCS_ALIVE, OK_TARGET, OK_OBSTACLES = 1, 2, 4
NAMED_VALUE_NAMES: tuple[str, ...] = (*DROP_NAMES.values(), TOTAL_NAME, OK_NAME)


def named_values(counters: Mapping[str, int]) -> dict[str, int]:
    """The NAMED_VALUE_INT values of a `WorldLink.counters()` / `WorldBuffer.counters()` mapping.

    Missing keys count as 0 (a buffer alone has no `gcs_alive`).
    """
    out = {name: int(counters.get(d.value, 0)) for d, name in DROP_NAMES.items()}
    out[TOTAL_NAME] = sum(out.values())
    out[OK_NAME] = ((OK_GCS_ALIVE if counters.get("gcs_alive") else 0)
                    | (OK_TARGET if counters.get("target_held") else 0)
                    | (OK_OBSTACLES if counters.get("obstacles_held") else 0))
    return out


def drop_summary(counters: Mapping[str, int]) -> str:
    """`World: 3 dropped (not_json 2, stale 1)`: the total and the non-zero classes, in Drop order."""
    counts = [(d.value, int(counters.get(d.value, 0))) for d in Drop]
    total = sum(n for _, n in counts)
    parts = ", ".join(f"{name} {n}" for name, n in counts if n)
    return f"World: {total} dropped ({parts})" if parts else "World: 0 dropped"


def undeclare_all(owner: Any, names: Sequence[str], what: str) -> None:
    """Undeclare the Zenoh entities held in `owner`'s attributes `names` and set them to None (idempotent).

    A session closed first has already undeclared them; that error (zenoh.ZError) is logged at debug.
    """
    for name in names:
        obj = getattr(owner, name)
        setattr(owner, name, None)
        if obj is not None:
            try:
                obj.undeclare()
            except Exception as exc:
                log.debug("%s: undeclare %s: %s", what, name, exc)
