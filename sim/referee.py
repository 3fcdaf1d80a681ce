"""The simulator's referee: TRUE clearance of the TRUE vehicle against the streamed obstacles, per physics step. Pure.

Feed it `set_obstacles`, `observe` after every plant step and `end_period` per control period; `report()`
cuts an interval (the wire form is fc.contracts.referee_codec). The rules are in sim/README.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from fc.contracts.referee_codec import Report
from fc.contracts.types import ZERO3, Obstacle, Quat, Vec3
from fc.contracts.world_codec import Drop

REPORT_EVERY_PERIODS = 10  # one report per 10 control periods (20 ms at 500 Hz)
MAX_LATENCY_S = 0.5  # an estimated latency beyond this is not believed (extrapolate from arrival instead)
DEFAULT_STALE_AFTER_S = 1.0  # sim time without a new obstacle set before it is dropped
NUMPY_ABOVE = 50  # obstacle count above which the numpy path is used


class Crash(NamedTuple):
    """A contact onset: the first step with clearance < 0 after one without."""

    t_s: float
    obstacle_id: str
    clearance_m: float


class Expiry(NamedTuple):
    """The obstacle set was dropped: not refreshed for `age_s` of sim time."""

    t_s: float
    age_s: float


def is_saturated(motors: Sequence[float], armed: bool) -> bool:
    """Armed and some motor command u_1..u_4 <= 0 or >= 1 (the sim's clipped commands: NaN is already 0)."""
    return armed and not (0.0 < motors[0] < 1.0 and 0.0 < motors[1] < 1.0 and 0.0 < motors[2] < 1.0
                          and 0.0 < motors[3] < 1.0)


class RefereeMeter:
    """Clearance, contact, tilt and saturation of the true vehicle, accumulated into report intervals."""

    __slots__ = ("_arr", "_i_id", "_i_min", "_i_periods", "_i_sat", "_i_sin2", "_known", "_moving",
                 "_numpy_above", "_p1", "_q1", "_p_contact", "_p_id", "_p_min", "_p_sin2", "_r_vehicle", "_stale_s",
                 "_static", "_t0", "_t1", "_t_rx", "_t_ref", "_offset", "_t_msg", "_touching", "_x_last",
                 "collided", "contacts", "drops_by_class", "expired", "obstacle_sets", "pending", "seq")

    def __init__(self, r_vehicle_m: float, p0_ned_m: Vec3 = ZERO3, t0_s: float = 0.0, *,
                 stale_after_s: float = DEFAULT_STALE_AFTER_S, numpy_above: int = NUMPY_ABOVE) -> None:
        """`p0_ned_m` / `t0_s`: the vehicle's position and the sim time at start (before any period)."""
        if not (math.isfinite(r_vehicle_m) and r_vehicle_m >= 0.0):
            raise ValueError(f"r_vehicle_m must be finite and >= 0, not {r_vehicle_m!r}")
        if not (math.isfinite(stale_after_s) and stale_after_s > 0.0):
            raise ValueError(f"stale_after_s must be finite and > 0, not {stale_after_s!r}")
        self._r_vehicle = float(r_vehicle_m)
        self._stale_s = float(stale_after_s)
        self._numpy_above = int(numpy_above)
        # obstacle truth, r = r_obstacle + r_vehicle: static (id, centre, r), moving (id, px, py, pz, vx, vy, vz,
        # r), or above numpy_above obstacles numpy arrays (ids, P (n, 3), V (n, 3), R (n,))
        self._known = False
        self._static: list[tuple[str, Vec3, float]] = []
        self._moving: list[tuple[str, float, float, float, float, float, float, float]] = []
        self._arr: tuple[list[str], Any, Any, Any] | None = None
        self._t_rx = 0.0  # sim time the current set arrived (staleness)
        self._t_ref = 0.0  # sim time the current set describes (extrapolation)
        self._offset: float | None = None  # sim time - publisher's clock: min over advancing samples
        self._t_msg: float | None = None
        self._touching = False
        self._x_last: Sequence[float] | None = None
        self._p1: Vec3 = (float(p0_ned_m[0]), float(p0_ned_m[1]), float(p0_ned_m[2]))
        self._q1: Quat = (1.0, 0.0, 0.0, 0.0)  # the true attitude at t1 (level, North, before any period)
        self._t0 = self._t1 = float(t0_s)
        self._reset_period()
        self._reset_interval()
        self.seq = 0
        self.collided = False
        self.contacts = 0  # contact onsets
        self.expired = 0  # obstacle sets dropped for staleness
        self.obstacle_sets = 0  # obstacle sets taken
        self.drops_by_class: dict[str, int] = {d.value: 0 for d in Drop}
        self.pending: list[Crash | Expiry] = []  # events for the shell to log (it clears the list)

    def _reset_period(self) -> None:
        self._p_min = math.inf
        self._p_id: str | None = None
        self._p_sin2 = 0.0  # max of qx^2 + qy^2 = sin^2(tilt / 2) (unit quaternion)
        self._p_contact = False

    def _reset_interval(self) -> None:
        self._i_min = math.inf
        self._i_id: str | None = None
        self._i_sin2 = 0.0
        self._i_periods = 0
        self._i_sat = 0

    # ------------------------------------------------------------------ inputs
    @property
    def r_vehicle_m(self) -> float:
        """The vehicle's collision radius [m]."""
        return self._r_vehicle

    @property
    def drops(self) -> int:
        """Obstacle payloads dropped so far, all classes."""
        return sum(self.drops_by_class.values())

    @property
    def known(self) -> bool:
        """An obstacle set is held (it may be empty)."""
        return self._known

    def record_drop(self, drop: Drop) -> None:
        """Count one obstacle payload that was not accepted."""
        self.drops_by_class[drop.value] += 1

    def set_obstacles(self, obstacles: Sequence[Obstacle], t_rx_s: float, t_msg_s: float | None = None) -> None:
        """The obstacle truth from now on: `obstacles`, received at sim time `t_rx_s`, stamped `t_msg_s`.

        The stamp is the publisher's (mission) clock. Its offset to sim time is estimated as the smallest
        `t_rx_s - t_msg_s` over the samples whose stamp advanced (a frozen or restarted clock resets it), so
        the obstacles are extrapolated from the instant they describe, not from their arrival: the
        transport latency does not bias the clearance. Without a stamp (or a usable offset) from arrival.
        """
        rv = self._r_vehicle
        t_rx = self._t_rx = float(t_rx_s)
        self._t_ref = t_rx
        if t_msg_s is not None and math.isfinite(t_msg_s):
            last = self._t_msg
            if last is None or t_msg_s < last:
                self._offset = None  # first sample, or the publisher's clock restarted
            elif t_msg_s > last:
                off = t_rx - t_msg_s
                if self._offset is None or off < self._offset:
                    self._offset = off
            self._t_msg = t_msg_s
            if self._offset is not None and t_msg_s > 0.0:
                self._t_ref = min(t_rx, max(t_rx - MAX_LATENCY_S, t_msg_s + self._offset))
        self._known = True
        self.obstacle_sets += 1
        self._static, self._moving, self._arr = [], [], None
        if len(obstacles) > self._numpy_above:
            self._arr = ([o.id for o in obstacles], np.array([o.p_ned_m for o in obstacles], dtype=float),
                         np.array([o.v_ned_m_s for o in obstacles], dtype=float),
                         np.array([o.radius_m + rv for o in obstacles], dtype=float))
            return
        for o in obstacles:
            p, v = o.p_ned_m, o.v_ned_m_s
            if v[0] == 0.0 and v[1] == 0.0 and v[2] == 0.0:
                self._static.append((o.id, (p[0], p[1], p[2]), o.radius_m + rv))
            else:
                self._moving.append((o.id, p[0], p[1], p[2], v[0], v[1], v[2], o.radius_m + rv))

    def _expire(self, t_s: float, age_s: float) -> None:
        self._known = False
        self._static, self._moving, self._arr = [], [], None
        self._touching = False
        self.expired += 1
        self.pending.append(Expiry(t_s, age_s))

    # ------------------------------------------------------------------ per physics step
    def observe(self, t_s: float, x: Sequence[float]) -> None:
        """One plant step done: state x (p NED, v NED, q_wxyz (unit), ...) at sim time t_s."""
        self._x_last = x
        s2 = x[7] * x[7] + x[8] * x[8]  # cos(tilt) = 1 - 2 (qx^2 + qy^2)
        if s2 > self._p_sin2:
            self._p_sin2 = s2
        if not self._known:
            return
        if t_s - self._t_rx > self._stale_s:
            self._expire(t_s, t_s - self._t_rx)
            return
        age = t_s - self._t_ref
        best = math.inf
        bid: str | None = None
        if self._arr is None:
            p = x[:3]
            dist = math.dist
            for oid, c, r in self._static:
                d = dist(p, c) - r
                if d < best:
                    best, bid = d, oid
            if self._moving:
                px, py, pz = p
                hypot = math.hypot
                for oid, ox, oy, oz, vx, vy, vz, r in self._moving:
                    d = hypot(ox + vx * age - px, oy + vy * age - py, oz + vz * age - pz) - r
                    if d < best:
                        best, bid = d, oid
        else:
            ids, P, V, R = self._arr
            D = P + V * age
            D -= x[:3]
            cl = np.sqrt(np.einsum("ij,ij->i", D, D)) - R
            i = int(np.argmin(cl))
            best, bid = float(cl[i]), ids[i]
        if bid is None:  # an empty set
            self._touching = False
            return
        if best < self._p_min:
            self._p_min, self._p_id = best, bid
        if best < 0.0:
            self._p_contact = True
            if not self._touching:
                self._touching = True
                self.contacts += 1
                self.pending.append(Crash(t_s, bid, best))
        else:
            self._touching = False

    def end_period(self, t1_s: float, saturated: bool) -> None:
        """One control period done (its last step at sim time t1_s): commit its samples to the interval."""
        if self._p_id is not None:
            if self._p_min < self._i_min:
                self._i_min, self._i_id = self._p_min, self._p_id
            if self._p_contact:
                self.collided = True
            self._p_min, self._p_id, self._p_contact = math.inf, None, False
        if self._p_sin2 > self._i_sin2:
            self._i_sin2 = self._p_sin2
        self._p_sin2 = 0.0
        self._i_periods += 1
        if saturated:
            self._i_sat += 1
        x = self._x_last
        if x is not None:
            self._p1 = (x[0], x[1], x[2])
            self._q1 = (x[6], x[7], x[8], x[9])
        self._t1 = t1_s

    # ------------------------------------------------------------------ output
    def report(self) -> Report:
        """The report of the periods committed since the previous report; the next interval starts at its t1_s."""
        c = max(-1.0, min(1.0, 1.0 - 2.0 * self._i_sin2))
        r = Report(self.seq, self._t0, self._t1, None if self._i_id is None else self._i_min, self._i_id,
                   self._i_id is not None and self._i_min < 0.0, self.collided,
                   math.degrees(math.acos(c)), self._i_periods, self._i_sat, self._p1, self.drops, self._q1)
        self.seq += 1
        self._t0 = self._t1
        self._reset_interval()
        return r
