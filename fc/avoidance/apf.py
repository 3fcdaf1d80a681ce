"""Avoidance planner of control.md 4: Khatib and dynamic APF velocity fields, and the reference generator. Pure.

`ApfPlanner.update` turns the measured vehicle state, the target and the obstacles (spheres, NED) into a
velocity command. Two variants:

- ``khatib``: the paper's field corrected (control.md 4.1), as a velocity field,
  ``v = k_p (p_T - p) + sum eta (1/rho - 1/rho_0) / rho^2 n`` over obstacles with surface distance
  ``rho = |p - c| - r - r_uav < rho_0`` (rho clamped to ``rho_min`` in the force), saturated.
- ``dynamic`` (default, control.md 4.2-4.3): target velocity matching, velocity-aware braking distance,
  predictive closest-approach virtual obstacles, goal weight ``w_g = min(|p_T - p| / rho_0, 1)``, a
  tangential term weighted by ``max(0, -u_T . n)`` with a tangent latched per obstacle id, and local-minimum
  detection with a 3 s escape towards a latched sub-goal to the right of the goal line. On top of that field
  (``vo_t_h_s > 0``, the default) a velocity-obstacle **sidestep and brake** (`ApfPlanner._sidestep`): every
  obstacle whose predicted closest approach (the measured velocity for the response lag, then the command)
  comes within ``r + r_uav + vo_margin_m`` inside the horizon gets a velocity across its relative path that
  opens the miss distance in the time left, and the approach speed to any obstacle is limited to what the lag
  and ``a_max`` can stop within the clearance. The Khatib terms then only serve as a last-resort floor, with
  the gain ``vo_eta_m3_s`` (0.1) instead of ``eta_m3_s``: with eta 4 their push along n (ahead of a crossing
  obstacle) took the vehicle out of the 2 m follow band, and the goal weight w_g ~ 0 near the target left it
  defenceless there (grazing collisions in the paper-m3/m4 campaign).

Cost is O(N) in obstacles. Below `numpy_min_obstacles` the obstacles are walked as plain floats; above it
(or whenever an `ObstacleArrays` is passed) the numpy path culls every row against the largest reach of
any term with one matrix product (cached |c|^2, preallocated buffers), tests the few near rows exactly
(conservatively) for an active real or predicted term and for a possible sidestep or brake, and evaluates
the selected ones with the same scalar code (or vectorised, when many). All paths compute the same
expressions (the vectorised sums may differ in the last bits); tests check that they agree.

Packing 1,000 `Obstacle` objects into arrays costs several updates (~0.4 ms in CPython here), so a caller
with a large obstacle set should build `ObstacleArrays` once per received world, or straight from its wire
lists (the planner also caches the packing of the last sequence object it saw, by identity).

fc.control.refgen's `ReferenceGenerator` (control.md 4.4) smooths the velocity command into (x_d, v_d, a_d) for the SMC.
"""

from __future__ import annotations

import itertools
import logging
import math
import statistics
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from fc.contracts.schema import ConfigError, num
from fc.contracts.types import ZERO3, Obstacle, Vec3
from fc.control.refgen import saturate_velocity

log = logging.getLogger(__name__)

_EPS_M = 1e-9  # lengths below this are "zero" for normalisation [m]
_EPS_V2 = 1e-12  # squared relative speeds below this are "no relative motion" [m^2/s^2]
vecdot = np.vecdot if hasattr(np, "vecdot") else (lambda a, b, axis=-1: (a * b).sum(axis=axis))
_TINY = 1e-300  # added to divisors that may be 0 when their numerator is then 0 too
NO_OBSTACLE_RHO_M = 1.0e6  # `min_rho_m` reported when no obstacle is seen (finite on purpose) [m]


@dataclass(frozen=True, slots=True)
class ApfConfig:
    """Avoidance field parameters (control.md 4.3 defaults; `apf:` in missions, APF_* parameters)."""

    variant: Literal["dynamic", "khatib"] = "dynamic"
    k_p_1_s: float = num(0.25, lo=0.0, lo_open=True, hi=10.0, unit="1/s", doc="attraction gain")
    eta_m3_s: float = num(4.0, lo=0.0, hi=1000.0, unit="m^3/s", doc="repulsion gain (paper's 'm')")
    rho_0_m: float = num(5.0, lo=0.0, lo_open=True, hi=100.0, unit="m", doc="influence distance")
    k_t: float = num(1.0, lo=0.0, hi=10.0, doc="tangential weight (dynamic)")
    a_max_m_s2: float = num(4.0, lo=0.0, lo_open=True, hi=50.0, unit="m/s^2", doc="braking for rho_eff")
    t_h_s: float = num(4.0, lo=0.0, hi=60.0, unit="s", doc="prediction horizon T_h")
    kappa_m_s: float = num(0.5, lo=0.0, hi=10.0, unit="m/s", doc="time penalty on predicted distance")
    v_max_m_s: float = num(3.0, lo=0.0, lo_open=True, hi=50.0, unit="m/s", doc="horizontal speed limit")
    vz_max_m_s: float = num(1.5, lo=0.0, lo_open=True, hi=20.0, unit="m/s", doc="vertical speed limit")
    r_uav_m: float = num(0.4, lo=0.0, hi=10.0, unit="m", doc="vehicle radius")
    rho_min_m: float = num(0.05, lo=0.0, lo_open=True, hi=10.0, unit="m", doc="clamp of rho in the force")
    tangent_min: float = num(0.2, lo=0.0, hi=1.0, doc="below this |u_T - (u_T.n) n| the latched tangent is used")
    lm_speed_m_s: float = num(0.1, lo=0.0, hi=10.0, unit="m/s", doc="stall: speed below this ...")
    lm_dist_m: float = num(1.0, lo=0.0, hi=100.0, unit="m", doc="... farther than this from the target ...")
    lm_stall_s: float = num(2.0, lo=0.0, lo_open=True, hi=60.0, unit="s", doc="... for this long")
    lm_progress_m: float = num(0.5, lo=0.0, hi=100.0, unit="m", doc="no progress: less than this ...")
    lm_window_s: float = num(5.0, lo=0.0, lo_open=True, hi=120.0, unit="s", doc="... in this window")
    escape_s: float = num(3.0, lo=0.0, hi=60.0, unit="s", doc="escape duration (0 disables escapes)")
    escape_offset_m: float = num(5.0, lo=0.0, lo_open=True, hi=100.0, unit="m", doc="sub-goal offset")
    rate_hz: float = num(50.0, lo=0.0, lo_open=True, hi=1000.0, unit="Hz", doc="planner rate")
    vo_t_h_s: float = num(4.0, lo=0.0, hi=60.0, unit="s",
                          doc="sidestep horizon: closest approaches within this are acted on (dynamic; 0: off)")
    vo_margin_m: float = num(0.5, lo=0.0, hi=10.0, unit="m", doc="sidestep: miss distance aimed at beyond r + r_uav")
    vo_k: float = num(1.0, lo=0.0, hi=10.0, doc="sidestep gain on (missing miss distance) / (time to closest approach)")
    vo_lag_s: float = num(1.0, lo=0.0, hi=10.0, unit="s",
                          doc="sidestep: the measured velocity is kept this long (reference generator lag 2/w_r)")
    vo_eta_m3_s: float = num(0.1, lo=0.0, hi=1000.0, unit="m^3/s",
                             doc="repulsion gain of the dynamic field while the sidestep is on (a last-resort floor)")

    def validate(self) -> None:
        if not self.rho_min_m < self.rho_0_m:
            raise ConfigError(f"rho_min_m: must be < rho_0_m ({self.rho_0_m}), got {self.rho_min_m}")


@dataclass(frozen=True, slots=True)
class ApfOutput:
    """One planner update."""

    v_cmd_ned_m_s: Vec3  # velocity command, saturated [m/s], NED
    min_rho_m: float  # smallest surface clearance |p - c| - r - r_uav seen [m] (<= 0: collision)
    n_active: int  # obstacles with clearance below rho_0
    escaping: bool  # the local-minimum escape is running
    escapes: int  # local-minimum detections since construction / reset


class ObstacleArrays:
    """Obstacles packed for the vectorised path: `data` rows x, y, z [m], vx, vy, vz [m/s] NED, radius [m].

    Rows with a non-finite position or radius are dropped; non-finite velocities become 0.
    """

    __slots__ = ("data", "ids")

    def __init__(self, ids: Sequence[str], data: np.ndarray) -> None:
        data = np.array(data, dtype=float, copy=True).reshape(7, -1)
        if len(ids) != data.shape[1]:
            raise ValueError(f"{len(ids)} ids for {data.shape[1]} obstacles")
        ok = np.isfinite(data[0]) & np.isfinite(data[1]) & np.isfinite(data[2]) & np.isfinite(data[6])
        ids_t = tuple(ids)
        if not ok.all():
            data = data[:, ok]
            ids_t = tuple(i for i, keep in zip(ids_t, ok.tolist()) if keep)
        data[3:6][~np.isfinite(data[3:6])] = 0.0
        data = np.ascontiguousarray(data)
        data.setflags(write=False)
        self.ids: tuple[str, ...] = ids_t
        self.data: np.ndarray = data

    @classmethod
    def from_obstacles(cls, obstacles: Sequence[Obstacle]) -> ObstacleArrays:
        """Pack a sequence of `Obstacle` (O(N) Python work: do it once per world, not per update)."""
        n = len(obstacles)
        chain = itertools.chain.from_iterable
        data = np.empty((7, n))
        data[0:3] = np.fromiter(chain([o.p_ned_m for o in obstacles]), dtype=float, count=3 * n).reshape(n, 3).T
        data[3:6] = np.fromiter(chain([o.v_ned_m_s for o in obstacles]), dtype=float, count=3 * n).reshape(n, 3).T
        data[6] = np.fromiter([o.radius_m for o in obstacles], dtype=float, count=n)
        return cls([o.id for o in obstacles], data)

    def __len__(self) -> int:
        return len(self.ids)


class _Consts:
    """Named 0-d float arrays."""

    def __init__(self, **values: float) -> None:
        for k, v in values.items():
            setattr(self, k, np.array(v))

    def __getattr__(self, name: str) -> np.ndarray:  # for type checkers; set in __init__
        raise AttributeError(name)


class _ArrayCache:
    """What the numpy path keeps per `ObstacleArrays` (by identity): views, r + r_uav, largest radius and
    speed, and preallocated scratch buffers (so an update allocates only on the few rows near the vehicle)."""

    __slots__ = ("arr", "buf", "c2", "c2_max", "cull", "d2", "data", "m2p", "n", "pcol", "pos", "rows", "rr",
                 "rr_max", "vob_max")

    def __init__(self, arr: ObstacleArrays, cfg: ApfConfig, reach_m: float) -> None:
        self.arr = arr
        data = arr.data
        self.data = data
        self.n = n = data.shape[1]
        self.pos = data[0:3]
        self.rr = rr = data[6] + cfg.r_uav_m
        self.rr_max = float(self.rr.max()) if n else 0.0
        self.vob_max = float(np.sqrt((data[3:6] * data[3:6]).sum(axis=0)).max()) if n else 0.0
        self.buf = np.empty((3, n))
        self.d2 = np.empty(n)
        self.pcol = np.empty((6, 1))  # p, v as a column
        self.c2 = c2 = (data[0:3] * data[0:3]).sum(axis=0)  # |c|^2 per row, for the cull
        self.c2_max = float(self.c2.max()) if n else 0.0
        # the cull's matrix: x, y, z, |c|^2 (with m2p = (-2p, 1): |c|^2 - 2 p.c in one product)
        self.cull = np.ascontiguousarray(np.vstack((data[0:3], c2)))
        self.m2p = np.ones(4)
        # the data rows, r + r_uav and the row index (exact as a float), taken together for the near rows
        self.rows = np.ascontiguousarray(np.vstack((data, rr, np.arange(n, dtype=float))))


def _unit_e3_cross(ax: float, ay: float) -> Vec3:
    """unit(e3 x a) = unit(-a_y, a_x, 0); East when a is vertical or zero."""
    h = math.hypot(ax, ay)
    if h > _EPS_M:
        return (-ay / h, ax / h, 0.0)
    return (0.0, 1.0, 0.0)


def _add_priority(bx: float, by: float, bz: float, sx: float, sy: float, sz: float, v_max: float,
                  vz_max: float) -> Vec3:
    """b + s within the limits, s first: the horizontal part of b is shrunk (never s) to keep |v_h| <= v_max;
    if s alone exceeds the limits it is saturated itself. Vertical: clamped to +-vz_max."""
    s2 = sx * sx + sy * sy
    if s2 >= v_max * v_max:
        return saturate_velocity(sx, sy, sz + bz, v_max, vz_max)
    hx, hy = bx + sx, by + sy
    if hx * hx + hy * hy > v_max * v_max:
        # largest k in [0, 1] with |k b_h + s_h| = v_max
        bb = bx * bx + by * by
        bs = bx * sx + by * sy
        k = (-bs + math.sqrt(max(bs * bs - bb * (s2 - v_max * v_max), 0.0))) / bb
        hx, hy = k * bx + sx, k * by + sy
    vz = bz + sz
    return hx, hy, (vz_max if vz > vz_max else -vz_max if vz < -vz_max else vz)


def _finite3(v: Sequence[float]) -> bool:
    return math.isfinite(v[0]) and math.isfinite(v[1]) and math.isfinite(v[2])


class ApfPlanner:
    """The avoidance field with its little state (latched tangents, local-minimum detector, escape).

    Deterministic: the output depends only on the sequence of `update` arguments.
    `numpy_min_obstacles` (sequences at least this long are packed and prefiltered with numpy) and
    `vector_min_candidates` (this many candidates or more are evaluated vectorised) pick the evaluation
    path; every path computes the same expressions.
    """

    def __init__(self, cfg: ApfConfig | None = None, *, numpy_min_obstacles: int = 100,
                 vector_min_candidates: int = 128) -> None:
        self.cfg = cfg if cfg is not None else ApfConfig()
        self.cfg.validate()
        self.numpy_min_obstacles = numpy_min_obstacles
        self.vector_min_candidates = vector_min_candidates
        c = self.cfg
        self._dynamic = c.variant == "dynamic"
        self._inv_rho0 = 1.0 / c.rho_0_m
        self._inv_2a = 0.5 / c.a_max_m_s2
        # an obstacle whose clearance, less what relative motion can remove within T_h or a braking
        # distance, is above this cannot contribute (the margin absorbs rounding between paths)
        self._reach = c.rho_0_m + 1e-6
        self._vo = self._dynamic and c.vo_t_h_s > 0.0
        self._eta = c.vo_eta_m3_s if self._vo else c.eta_m3_s  # the Khatib terms' gain
        # the command is saturated before the sidestep, so |v_cmd - v_ob| <= v_lim + |v_ob|
        # the base command is saturated before the sidestep: |c| <= v_lim
        self._v_lim = math.hypot(c.v_max_m_s, c.vz_max_m_s)
        lag = min(c.vo_lag_s, c.vo_t_h_s)
        self._vo_far = self._v_lim * (c.vo_t_h_s - lag)  # what the command can close after the lag [m]
        # the numpy cull's sidestep reach: margin + |v|_max lag + vo_far + |v_ob|_max (T_h - lag)
        self._vo_lag, self._vo_ob_t, self._vo_cull = lag, c.vo_t_h_s - lag, c.vo_margin_m + self._vo_far
        # the brake can act only where v_b(rho) < v_lim: rho < rho_brake
        self._rho_brake = 0.5 * c.a_max_m_s2 * ((self._v_lim / c.a_max_m_s2 + c.vo_lag_s) ** 2 - c.vo_lag_s ** 2)
        self._cache: _ArrayCache | None = None
        # constants of the numpy path as 0-d arrays (a Python float operand costs a conversion per operation)
        self._k = _Consts(zero=0.0, tiny=_TINY, rho_0=c.rho_0_m, reach=self._reach, inv_2a=self._inv_2a,
                          kappa=c.kappa_m_s, neg_t_h=-c.t_h_s - 1e-9,
                          neg_t_clip=-max(c.t_h_s, c.vo_t_h_s, c.vo_lag_s) - 1e-9, rho_brake=self._rho_brake + 1e-6)
        self._vo_after = max(c.vo_t_h_s - c.vo_lag_s, 0.0)
        self._vo_miss = c.vo_margin_m + 1e-6  # the threat prefilter's miss distance beyond r + r_uav
        self._vo_rows: tuple[np.ndarray, ...] | None = None  # rows near the vehicle, for `_threats_numpy`
        self._vo_ids: tuple[str, ...] = ()
        self._threats: list[tuple[str, float, float, float, float, float, float, float]] = []
        self._vo_side: dict[str, Vec3] = {}  # latched sidestep direction per obstacle id (head-on encounters)
        self._tangent: dict[str, Vec3] = {}  # latched tangent per obstacle id (real obstacles)
        self._tangent_pred: dict[str, Vec3] = {}  # ... and per predicted virtual obstacle
        self._packed: tuple[object, ObstacleArrays] | None = None
        self._escapes = 0
        self._last_t: float | None = None
        self._escape_until: float | None = None
        self._subgoal: Vec3 | None = None
        self._stall_since: float | None = None
        self._prog_t: float | None = None
        self._prog_d = 0.0

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget latches, detector timers, escape and the escape count."""
        self._tangent.clear()
        self._tangent_pred.clear()
        self._vo_side.clear()
        self._packed = None
        self._escapes = 0
        self._last_t = None
        self._reset_timers()

    def _reset_timers(self) -> None:
        self._escape_until = None
        self._subgoal = None
        self._stall_since = None
        self._prog_t = None

    @property
    def escapes(self) -> int:
        """Local-minimum detections since construction or `reset`."""
        return self._escapes

    def carry_escapes(self, count: int) -> None:
        """Keep the escape count of a planner this one replaces (a parameter change)."""
        self._escapes = count

    # ------------------------------------------------------------------ update
    def update(self, t_s: float, p_ned_m: Vec3, v_ned_m_s: Vec3, target: Obstacle | None,
               obstacles: Sequence[Obstacle] | ObstacleArrays, *, k_p_1_s: float | None = None) -> ApfOutput:
        """Velocity command [m/s] NED for the vehicle at `p_ned_m` [m] moving at `v_ned_m_s` [m/s].

        `target` None (or non-finite) holds position: zero attraction, repulsion still acts. `t_s` [s]
        drives the local-minimum timers; a time going backwards resets them. `k_p_1_s` [1/s] overrides
        the attraction gain for this call (e.g. a goto mode; None: `cfg.k_p_1_s`). Never returns NaN or
        Inf: a non-finite vehicle state gives a zero command.
        """
        c = self.cfg
        px, py, pz = p_ned_m
        vx, vy, vz = v_ned_m_s
        if not math.isfinite(t_s + px + py + pz + vx + vy + vz):
            log.warning("apf: non-finite vehicle state, commanding zero velocity")
            return ApfOutput(ZERO3, NO_OBSTACLE_RHO_M, 0, False, self._escapes)
        if self._last_t is not None and t_s < self._last_t:
            self._reset_timers()
        self._last_t = t_s

        goal: Vec3 | None = None
        goal_v: Vec3 = ZERO3
        if target is not None:
            gp = target.p_ned_m
            if math.isfinite(gp[0] + gp[1] + gp[2]):
                goal = gp
                gv = target.v_ned_m_s
                if self._dynamic and math.isfinite(gv[0] + gv[1] + gv[2]):
                    goal_v = gv
        escaping = False
        if goal is not None and self._dynamic and c.escape_s > 0.0:
            escaping = self._local_minimum(t_s, px, py, pz, vx, vy, vz, goal)
            if escaping and self._subgoal is not None:
                goal, goal_v = self._subgoal, ZERO3

        if goal is None:
            ax = ay = az = ux = uy = uz = 0.0
            w_g = 1.0
        else:
            ex, ey, ez = goal[0] - px, goal[1] - py, goal[2] - pz
            dist = math.sqrt(ex * ex + ey * ey + ez * ez)
            k_p = c.k_p_1_s if k_p_1_s is None or not math.isfinite(k_p_1_s) else k_p_1_s
            ax, ay, az = goal_v[0] + k_p * ex, goal_v[1] + k_p * ey, goal_v[2] + k_p * ez
            if dist > _EPS_M:
                ux, uy, uz = ex / dist, ey / dist, ez / dist
            else:
                ux = uy = uz = 0.0
            w_g = (dist * self._inv_rho0 if dist < c.rho_0_m else 1.0) if self._dynamic else 1.0

        self._threats.clear()
        self._vo_rows = None
        if isinstance(obstacles, ObstacleArrays):
            fx, fy, fz, min_rho, n_active = self._field_numpy(px, py, pz, vx, vy, vz, ux, uy, uz, obstacles)
        elif len(obstacles) >= self.numpy_min_obstacles:
            packed = self._packed
            if packed is not None and packed[0] is obstacles:
                arr = packed[1]
            else:
                arr = ObstacleArrays.from_obstacles(obstacles)
                self._packed = (obstacles, arr)
            fx, fy, fz, min_rho, n_active = self._field_numpy(px, py, pz, vx, vy, vz, ux, uy, uz, arr)
        else:
            fx, fy, fz, min_rho, n_active = self._field_float(px, py, pz, vx, vy, vz, ux, uy, uz, obstacles)

        cx, cy, cz = saturate_velocity(ax + w_g * fx, ay + w_g * fy, az + w_g * fz, c.v_max_m_s, c.vz_max_m_s)
        if self._vo_rows is not None:
            self._threats_numpy(cx, cy, cz, px, py, pz, vx, vy, vz)
        if self._threats:
            cx, cy, cz = self._sidestep(vx, vy, vz, cx, cy, cz)
        if not math.isfinite(cx + cy + cz):
            log.warning("apf: non-finite command (bad obstacle data?), commanding zero velocity")
            cx = cy = cz = 0.0
        if not min_rho < NO_OBSTACLE_RHO_M:
            min_rho = NO_OBSTACLE_RHO_M
        return ApfOutput((cx, cy, cz), min_rho, n_active, escaping, self._escapes)

    # ------------------------------------------------------------------ local minimum
    def _local_minimum(self, t: float, px: float, py: float, pz: float, vx: float, vy: float, vz: float,
                       goal: Vec3) -> bool:
        """Run the detectors of control.md 4.2; True while an escape runs (starting one when detected).

        Stall: |v| < lm_speed with |p - p_T| > lm_dist for lm_stall_s. No progress (only while
        |p - p_T| > rho_0): an anchor (t, |p - p_T|) is moved whenever the distance has shrunk by
        lm_progress_m since it; lm_window_s without that is a detection. Both restart after an escape.
        """
        c = self.cfg
        if self._escape_until is not None:
            if t < self._escape_until:
                return True
            self._reset_timers()
        ex, ey, ez = goal[0] - px, goal[1] - py, goal[2] - pz
        dist = math.sqrt(ex * ex + ey * ey + ez * ez)
        detected = False
        if vx * vx + vy * vy + vz * vz < c.lm_speed_m_s * c.lm_speed_m_s and dist > c.lm_dist_m:
            if self._stall_since is None:
                self._stall_since = t
            elif t - self._stall_since >= c.lm_stall_s:
                detected = True
        else:
            self._stall_since = None
        if dist > c.rho_0_m:
            if self._prog_t is None or dist < self._prog_d - c.lm_progress_m:
                self._prog_t, self._prog_d = t, dist
            elif t - self._prog_t >= c.lm_window_s:
                detected = True
        else:
            self._prog_t = None
        if not detected:
            return False
        self._reset_timers()
        sx, sy, _ = _unit_e3_cross(ex, ey)
        self._subgoal = (px + c.escape_offset_m * sx, py + c.escape_offset_m * sy, pz)
        self._escape_until = t + c.escape_s
        self._escapes += 1
        log.info("apf: local minimum at t=%.2f s (escape %d), sub-goal %s", t, self._escapes, self._subgoal)
        return True

    # ------------------------------------------------------------------ scalar field
    def _tangent_of(self, latch: dict[str, Vec3], key: str, nx: float, ny: float, nz: float,
                    ux: float, uy: float, uz: float, un: float) -> Vec3:
        """t = unit(u_T - (u_T.n) n), latched per id; the latch (first: unit(e3 x n)) when that is short."""
        sx, sy, sz = ux - un * nx, uy - un * ny, uz - un * nz
        s = math.sqrt(sx * sx + sy * sy + sz * sz)
        if s >= self.cfg.tangent_min and s > _EPS_M:
            inv = 1.0 / s
            t = (sx * inv, sy * inv, sz * inv)
            latch[key] = t
            return t
        t_old = latch.get(key)
        if t_old is None:
            t_old = _unit_e3_cross(nx, ny)
            latch[key] = t_old
        return t_old

    def _contrib(self, oid: str, dx: float, dy: float, dz: float, d: float, rho: float, rr: float,
                 wx: float, wy: float, wz: float, dv2: float, ux: float, uy: float, uz: float) -> Vec3:
        """Unweighted repulsion sum of m_i (n_i + k_t max(0, -u.n_i) t_i), real and predicted, of one obstacle.

        (dx, dy, dz) = p - c, d = its norm, rr = r + r_uav, rho = d - rr, w = v - v_ob, dv2 = |w|^2.
        """
        c = self.cfg
        rho_0, rho_min, eta, inv_rho0 = c.rho_0_m, c.rho_min_m, self._eta, self._inv_rho0
        dynamic = self._dynamic
        if d > _EPS_M:
            inv = 1.0 / d
            nx, ny, nz = dx * inv, dy * inv, dz * inv
        else:  # at the centre: push sideways of the goal line (East without a goal)
            nx, ny, nz = _unit_e3_cross(ux, uy)
        fx = fy = fz = 0.0
        if dynamic:
            v_ro = -(wx * nx + wy * ny + wz * nz)
            rho_e = rho - v_ro * v_ro * self._inv_2a if v_ro > 0.0 else rho
        else:
            rho_e = rho
        rp = rho_e if rho_e > rho_min else rho_min
        if rp < rho_0:
            m = eta * (1.0 / rp - inv_rho0) / (rp * rp)
            gx, gy, gz = nx, ny, nz
            if dynamic:
                un = ux * nx + uy * ny + uz * nz
                if un < 0.0:
                    tx, ty, tz = self._tangent_of(self._tangent, oid, nx, ny, nz, ux, uy, uz, un)
                    wt = -un * c.k_t
                    gx, gy, gz = gx + wt * tx, gy + wt * ty, gz + wt * tz
            fx, fy, fz = m * gx, m * gy, m * gz
        if dynamic and dv2 > _EPS_V2:
            ts = -(dx * wx + dy * wy + dz * wz) / dv2
            if 0.0 < ts < c.t_h_s:
                qx, qy, qz = dx + wx * ts, dy + wy * ts, dz + wz * ts
                dq = math.sqrt(qx * qx + qy * qy + qz * qz)
                rho_p = dq - rr + c.kappa_m_s * ts
                rp = rho_p if rho_p > rho_min else rho_min
                if rp < rho_0:
                    if dq > _EPS_M:
                        inv = 1.0 / dq
                        mx, my, mz = qx * inv, qy * inv, qz * inv
                    else:
                        mx, my, mz = nx, ny, nz
                    m = eta * (1.0 / rp - inv_rho0) / (rp * rp)
                    gx, gy, gz = mx, my, mz
                    un = ux * mx + uy * my + uz * mz
                    if un < 0.0:
                        tx, ty, tz = self._tangent_of(self._tangent_pred, oid, mx, my, mz, ux, uy, uz, un)
                        wt = -un * c.k_t
                        gx, gy, gz = gx + wt * tx, gy + wt * ty, gz + wt * tz
                    fx, fy, fz = fx + m * gx, fy + m * gy, fz + m * gz
        return (fx, fy, fz)

    def _field_float(self, px: float, py: float, pz: float, vx: float, vy: float, vz: float,
                     ux: float, uy: float, uz: float,
                     obstacles: Sequence[Obstacle]) -> tuple[float, float, float, float, int]:
        c = self.cfg
        rho_0, r_uav, t_h, inv_2a, reach = c.rho_0_m, c.r_uav_m, c.t_h_s, self._inv_2a, self._reach
        dynamic = self._dynamic
        sqrt = math.sqrt
        contrib = self._contrib
        vo, vo_margin, vo_t, threats, rho_brake = self._vo, c.vo_margin_m, c.vo_t_h_s, self._threats, self._rho_brake
        # what the vehicle can close on a static point within the horizon: measured speed for the lag, then
        # the (saturated) command; an obstacle adds |v_ob| T_h (a conservative bound of `_sidestep`)
        vo_reach = sqrt(vx * vx + vy * vy + vz * vz) * min(c.vo_lag_s, vo_t) + self._vo_far
        fx = fy = fz = 0.0
        min_rho = math.inf
        n_active = 0
        wx = wy = wz = dv2 = 0.0
        for o in obstacles:
            cx, cy, cz = o.p_ned_m
            dx, dy, dz = px - cx, py - cy, pz - cz
            d = sqrt(dx * dx + dy * dy + dz * dz)
            rr = o.radius_m + r_uav
            rho = d - rr
            if rho < min_rho:
                min_rho = rho
            if rho < rho_0:
                n_active += 1
            if dynamic:
                ovx, ovy, ovz = o.v_ned_m_s
                if vo:
                    sv = ovx * ovx + ovy * ovy + ovz * ovz
                    if sv < math.inf:
                        if rho - vo_margin < sqrt(sv) * vo_t + vo_reach or rho < rho_brake:
                            threats.append((o.id, dx, dy, dz, ovx, ovy, ovz, rr))
                    elif rho - vo_margin < vo_reach or rho < rho_brake:  # bad velocity: taken as static
                        threats.append((o.id, dx, dy, dz, 0.0, 0.0, 0.0, rr))
                wx, wy, wz = vx - ovx, vy - ovy, vz - ovz
                if not rho < reach:
                    # beyond rho_0 only approaching obstacles, (p - c).(v - v_ob) < 0, can act (braking
                    # distance, prediction); bound what they can take off the clearance within T_h
                    if dx * wx + dy * wy + dz * wz >= 0.0:
                        continue
                    dv2 = wx * wx + wy * wy + wz * wz
                    if not dv2 < math.inf:  # non-finite obstacle velocity: take the obstacle as static
                        wx, wy, wz = vx, vy, vz
                        dv2 = vx * vx + vy * vy + vz * vz
                    dvn = sqrt(dv2)
                    b = dvn * inv_2a
                    if not rho - dvn * (t_h if t_h > b else b) < reach:
                        continue
                else:
                    dv2 = wx * wx + wy * wy + wz * wz
                    if not dv2 < math.inf:
                        wx, wy, wz = vx, vy, vz
                        dv2 = vx * vx + vy * vy + vz * vz
            elif not rho < reach:
                continue
            gx, gy, gz = contrib(o.id, dx, dy, dz, d, rho, rr, wx, wy, wz, dv2, ux, uy, uz)
            fx += gx
            fy += gy
            fz += gz
        return fx, fy, fz, min_rho, n_active

    # ------------------------------------------------------------------ numpy field
    def _cache_of(self, arr: ObstacleArrays) -> _ArrayCache:
        cache = self._cache
        if cache is None or cache.arr is not arr:
            cache = _ArrayCache(arr, self.cfg, self._reach)
            self._cache = cache
        return cache

    def _field_numpy(self, px: float, py: float, pz: float, vx: float, vy: float, vz: float,
                     ux: float, uy: float, uz: float,
                     arr: ObstacleArrays) -> tuple[float, float, float, float, int]:
        """Vectorised prefilter, then the candidates' field (scalar for few, vectorised for many).

        1. squared distances of all obstacles in preallocated buffers against one radius R (the largest
           reach of any term: field, prediction, sidestep, brake; from the cached largest radius and speed);
        2. on the few inside R, exact (conservative by 1e-6) activity tests of the real and predicted terms;
        3. the scalar `_contrib` on the active ones (the same float operations as `_field_float`).
        The clearance minimum is taken on the rows inside R when that is provably the global one.
        The rows inside R are kept for the sidestep (`_threats_numpy`).
        """
        c = self.cfg
        cache = self._cache
        if cache is None or cache.arr is not arr:
            cache = self._cache_of(arr)
        n = cache.n
        if n == 0:
            return 0.0, 0.0, 0.0, math.inf, 0
        dynamic = self._dynamic
        # the cull: q = |c|^2 - 2 p.c = |p - c|^2 - |p|^2 from one matrix product and the cached |c|^2
        # (cancellation is covered by a slack; the near rows then get exact distances)
        m2p = cache.m2p
        m2p[0], m2p[1], m2p[2] = -2.0 * px, -2.0 * py, -2.0 * pz
        q = cache.d2
        np.dot(m2p, cache.cull, out=q)
        p2 = px * px + py * py + pz * pz
        reach = self._reach
        if dynamic:
            s_max = math.sqrt(vx * vx + vy * vy + vz * vz) + cache.vob_max
            r_max = reach + s_max * max(s_max * self._inv_2a, c.t_h_s)
            if self._vo:
                r_max = max(r_max, self._vo_cull + s_max * self._vo_lag + cache.vob_max * self._vo_ob_t,
                            self._rho_brake)
        else:
            r_max = reach
        r_out = r_max + cache.rr_max + 1e-6
        slack = 1e-9 * (p2 + cache.c2_max) + 1e-6
        near = (q < np.array(r_out * r_out - p2 + slack)).nonzero()[0]
        k = near.size
        if k == 0:
            return 0.0, 0.0, 0.0, self._min_rho_all(cache, px, py, pz), 0
        rows = cache.rows.take(near, axis=1)  # data rows, r + r_uav, index
        pcol = cache.pcol
        pcol[0, 0] = px
        pcol[1, 0] = py
        pcol[2, 0] = pz
        pcol[3, 0] = vx
        pcol[4, 0] = vy
        pcol[5, 0] = vz
        dpw = (pcol - rows[0:6]).reshape(2, 3, k)  # p - c, v - v_ob
        dpk = dpw[0]
        gram = vecdot(dpw[:, None], dpw[None, :], axis=2)  # (dp.dp, dp.w), (w.dp, w.w)
        d2k = gram[0, 0]
        rr = rows[7]
        rho = np.sqrt(d2k)
        rho -= rr
        min_rho = min(rho.tolist())
        if not min_rho <= r_out - cache.rr_max:  # an obstacle outside R might be closer (to its surface)
            min_rho = self._min_rho_all(cache, px, py, pz)
        kk = self._k
        ids = arr.ids
        if dynamic:
            w = dpw[1]  # v - v_ob
            dot = gram[0, 1]  # (p - c).(v - v_ob)
            dv2 = gram[1, 1]
            # real term: rho_eff = rho - v_ro^2 / (2 a) >= rho - |dv|^2 / (2 a)
            act = rho - dv2 * kk.inv_2a < kk.reach
            # predicted term: t* = -dot / dv2 in (0, T_h), |dp + dv t*| - rr + kappa t* < rho_0. With t the
            # closest time clipped to [0, T] (T >= T_h), |dp + dv t| <= that distance whenever t* is in
            # range, so |dp + dv t| - rr + kappa t < reach is a superset (decided by the scalar code)
            # (t* <= 0 needs no test of its own: then t = 0 and the test is rho < reach, as the real term's)
            x = dot / (dv2 + kk.tiny)  # -t*
            tn = np.minimum(x, kk.zero)
            np.maximum(tn, kk.neg_t_clip, out=tn)  # -t
            qv = w * tn
            np.subtract(dpk, qv, out=qv)  # dp + dv t
            mq = vecdot(qv, qv, axis=0)
            np.sqrt(mq, out=mq)
            mq -= rr  # clearance of the measured line's closest point over [0, T]
            act |= (x > kk.neg_t_h) & (mq - kk.kappa * tn < kk.reach)
            if self._vo:
                self._vo_rows = (rows, rho, mq)
                self._vo_ids = ids
            sel = act.nonzero()[0]
        else:
            sel = (rho < kk.reach).nonzero()[0]
        # every obstacle within rho_0 is selected (rho < reach), so n_active is counted on the selection
        if sel.size == 0:
            return 0.0, 0.0, 0.0, min_rho, 0
        if sel.size >= self.vector_min_candidates:
            f = self._contrib_vector(near[sel], ids, rows[0:7, sel], px, py, pz, vx, vy, vz, ux, uy, uz)
            return f[0], f[1], f[2], min_rho, f[3]
        contrib = self._contrib
        r_uav, rho_0 = c.r_uav_m, c.rho_0_m
        fx = fy = fz = 0.0
        w1 = w2 = w3 = v2 = 0.0
        n_active = 0
        for cx, cy, cz, ovx, ovy, ovz, r, _, i in rows.take(sel, axis=1).T.tolist():
            a, b, e = px - cx, py - cy, pz - cz
            di = math.sqrt(a * a + b * b + e * e)
            rri = r + r_uav
            if di - rri < rho_0:
                n_active += 1
            if dynamic:
                w1, w2, w3 = vx - ovx, vy - ovy, vz - ovz
                v2 = w1 * w1 + w2 * w2 + w3 * w3
                if not v2 < math.inf:  # as `_field_float` (unreachable: packing zeroes bad velocities)
                    w1, w2, w3 = vx, vy, vz
                    v2 = vx * vx + vy * vy + vz * vz
            gx, gy, gz = contrib(ids[int(i)], a, b, e, di, di - rri, rri, w1, w2, w3, v2, ux, uy, uz)
            fx += gx
            fy += gy
            fz += gz
        return fx, fy, fz, min_rho, n_active

    def _min_rho_all(self, cache: _ArrayCache, px: float, py: float, pz: float) -> float:
        """min(|p - c| - r - r_uav) over every row (exact differences, in the cache's buffers)."""
        pcol, buf, d2 = cache.pcol[0:3], cache.buf, cache.d2
        pcol[0, 0] = px
        pcol[1, 0] = py
        pcol[2, 0] = pz
        np.subtract(cache.pos, pcol, out=buf)
        np.multiply(buf, buf, out=buf)
        np.add(buf[0], buf[1], out=d2)
        d2 += buf[2]
        np.sqrt(d2, out=d2)
        d2 -= cache.rr
        return float(d2.min())

    def _threats_numpy(self, cx: float, cy: float, cz: float, px: float, py: float, pz: float, vx: float, vy: float,
                       vz: float) -> None:
        """Append to the threat list the rows near enough (`_field_numpy`) that `_sidestep` may act on them.

        A superset, from the measured relative motion dp + w t (w = v - v_ob) only: `_sidestep` acts on an
        approach inside the lag window closer than R = r + r_uav + vo_margin (on that line), or on one after
        the lag along e + w_c t with w_c = w + g, g = c - v, whose point at t_c <= T_h - lag is |g| t_c from
        the measured line's point at lag + t_c. So the measured line's closest point over
        [0, max(T_h, lag)] is within R + |g| max(T_h - lag, 0) for every obstacle it can act on; the brake
        adds the clearances below `_rho_brake`.
        """
        assert self._vo_rows is not None
        rows, rho, mq = self._vo_rows
        kk = self._k
        gx, gy, gz = cx - vx, cy - vy, cz - vz
        # mq: clearance of the measured line's closest point over [0, T], T >= max(T_h_vo, lag)
        threat = mq < np.array(self._vo_miss + math.sqrt(gx * gx + gy * gy + gz * gz) * self._vo_after)
        threat |= rho < kk.rho_brake
        sel = threat.nonzero()[0]
        if sel.size:
            ids = self._vo_ids
            r_uav = self.cfg.r_uav_m
            append = self._threats.append
            # the float operations of `_field_float` on the raw rows
            for ox, oy, oz, ovx, ovy, ovz, r, _, i in rows.take(sel, axis=1).T.tolist():
                append((ids[int(i)], px - ox, py - oy, pz - oz, ovx, ovy, ovz, r + r_uav))

    def _sidestep(self, vx: float, vy: float, vz: float, cx: float, cy: float, cz: float) -> Vec3:
        """Velocity-obstacle sidestep added to the (saturated) command `c` [m/s] for the collected threats.

        The vehicle is predicted to keep its measured velocity `v` for the response lag tau = vo_lag_s and
        to fly `c` afterwards. Per obstacle (dp = p - c_ob, moving at v_ob): the offset after the lag is
        dp' = dp + (v - v_ob) tau and the closest approach from there, with w = c - v_ob, is q = dp' + w t*
        at t* = -(dp'.w)/|w|^2 after the lag. If that approach is closing, comes within
        vo_t_h_s of now and misses by less than R = r + r_uav + vo_margin, the command gets
        vo_k (R - |q|) / max(t*, t_min) along unit(q): the miss is opened to R across the relative path,
        not along it. (A closest approach already inside the lag window counts with t* = t_min.)
        Head-on (|q| ~ 0): a latched horizontal normal of w. The sidesteps add up and keep priority in
        the speed limits (`_add_priority`).
        """
        c = self.cfg
        sqrt = math.sqrt
        margin, horizon, k, lag = c.vo_margin_m, c.vo_t_h_s, c.vo_k, c.vo_lag_s
        t_min = 0.1
        sx = sy = sz = 0.0
        for key, dx, dy, dz, ovx, ovy, ovz, rr in self._threats:
            r_s = rr + margin
            # lag phase: the measured relative velocity
            ux, uy, uz = vx - ovx, vy - ovy, vz - ovz
            u2 = ux * ux + uy * uy + uz * uz
            t1 = -(dx * ux + dy * uy + dz * uz) / u2 if u2 > _EPS_V2 else 0.0
            if 0.0 < t1 < lag:
                qx, qy, qz = dx + ux * t1, dy + uy * t1, dz + uz * t1
                q2 = qx * qx + qy * qy + qz * qz
                if q2 < r_s * r_s:
                    # closest approach inside the lag window: as urgent as it gets
                    self._push_side(key, qx, qy, qz, q2, ux, uy, uz)
                    ex, ey, ez = self._vo_side[key]
                    dv = k * (r_s - sqrt(q2)) / t_min
                    sx, sy, sz = sx + dv * ex, sy + dv * ey, sz + dv * ez
                    continue
            ex, ey, ez = dx + ux * lag, dy + uy * lag, dz + uz * lag
            wx, wy, wz = cx - ovx, cy - ovy, cz - ovz
            w2 = wx * wx + wy * wy + wz * wz
            if not w2 > _EPS_V2:
                continue
            b = -(ex * wx + ey * wy + ez * wz)
            if b <= 0.0:
                continue  # not closing after the lag
            t_c = b / w2
            if t_c + lag > horizon:
                continue
            qx, qy, qz = ex + wx * t_c, ey + wy * t_c, ez + wz * t_c
            q2 = qx * qx + qy * qy + qz * qz
            if q2 >= r_s * r_s:
                continue
            self._push_side(key, qx, qy, qz, q2, wx, wy, wz)
            side = self._vo_side[key]
            dv = k * (r_s - sqrt(q2)) / (t_c if t_c > t_min else t_min)
            sx, sy, sz = sx + dv * side[0], sy + dv * side[1], sz + dv * side[2]
        if not (sx == 0.0 and sy == 0.0 and sz == 0.0):
            cx, cy, cz = _add_priority(cx, cy, cz, sx, sy, sz, c.v_max_m_s, c.vz_max_m_s)
        # brake: never fly at an obstacle faster than the lag and a_max can stop within the clearance
        # (plus what a receding obstacle opens by itself)
        # (beyond rho_brake v_b >= v_lim >= |c| >= the approach speed: no cut; 1 mm spare for rounding)
        a_b, rho_brake = c.a_max_m_s2, self._rho_brake + 1e-3
        for _, dx, dy, dz, ovx, ovy, ovz, rr in self._threats:
            d2 = dx * dx + dy * dy + dz * dz
            r_b = rr + rho_brake
            if d2 >= r_b * r_b:
                continue
            d = sqrt(d2)
            if not d > _EPS_M:
                continue
            nx, ny, nz = dx / d, dy / d, dz / d
            approach = -(cx * nx + cy * ny + cz * nz)
            if approach <= 0.0:
                continue
            rho = d - rr
            v_b = a_b * (sqrt(lag * lag + 2.0 * rho / a_b) - lag) if rho > 0.0 else 0.0
            recede = -(ovx * nx + ovy * ny + ovz * nz)
            if recede > 0.0:
                v_b += recede
            if approach > v_b:
                cut = approach - v_b
                cx, cy, cz = cx + cut * nx, cy + cut * ny, cz + cut * nz
        return cx, cy, cz

    def _push_side(self, key: str, qx: float, qy: float, qz: float, q2: float, wx: float, wy: float,
                   wz: float) -> None:
        """Latch unit(q) as the sidestep direction of `key`; keep the latch (first: unit(e3 x w)) if q ~ 0."""
        if q2 > 1e-6:
            inv = 1.0 / math.sqrt(q2)
            self._vo_side[key] = (qx * inv, qy * inv, qz * inv)
        elif key not in self._vo_side:
            self._vo_side[key] = _unit_e3_cross(wx, wy)

    def _tangents_vector(self, latch: dict[str, Vec3], idx: np.ndarray, ids: tuple[str, ...],
                         sel: np.ndarray, nx: np.ndarray, ny: np.ndarray, nz: np.ndarray,
                         ux: float, uy: float, uz: float, un: np.ndarray) -> tuple[np.ndarray, ...]:
        """Vector form of `_tangent_of` for the rows `sel` (other rows get t = 0)."""
        sx, sy, sz = ux - un * nx, uy - un * ny, uz - un * nz
        s = np.sqrt(sx * sx + sy * sy + sz * sz)
        good = sel & (s >= self.cfg.tangent_min) & (s > _EPS_M)
        inv = np.divide(1.0, s, out=np.zeros_like(s), where=good)
        tx, ty, tz = sx * inv, sy * inv, sz * inv
        g = np.flatnonzero(good)
        if g.size:
            latch.update(zip([ids[i] for i in idx[g].tolist()],
                             zip(tx[g].tolist(), ty[g].tolist(), tz[g].tolist())))
        for j in np.flatnonzero(sel & ~good).tolist():
            key = ids[int(idx[j])]
            t_old = latch.get(key)
            if t_old is None:
                t_old = _unit_e3_cross(float(nx[j]), float(ny[j]))
                latch[key] = t_old
            tx[j], ty[j], tz[j] = t_old
        return tx, ty, tz

    def _contrib_vector(self, idx: np.ndarray, ids: tuple[str, ...], rows: np.ndarray, px: float, py: float,
                        pz: float, vx: float, vy: float, vz: float, ux: float, uy: float,
                        uz: float) -> tuple[float, float, float, int]:
        """`_contrib` summed over many candidates at once (same expressions); `rows` = their data columns.

        Returns the force and the number of candidates within rho_0.
        """
        c = self.cfg
        rho_0 = c.rho_0_m
        dx, dy, dz = px - rows[0], py - rows[1], pz - rows[2]
        d = np.sqrt(dx * dx + dy * dy + dz * dz)
        rr = rows[6] + c.r_uav_m
        rho = d - rr
        n_active = int(np.count_nonzero(rho < rho_0))
        safe = d > _EPS_M
        inv = np.divide(1.0, d, out=np.zeros_like(d), where=safe)
        n0 = _unit_e3_cross(ux, uy)
        nx = np.where(safe, dx * inv, n0[0])
        ny = np.where(safe, dy * inv, n0[1])
        nz = np.where(safe, dz * inv, n0[2])
        if self._dynamic:
            wx, wy, wz = vx - rows[3], vy - rows[4], vz - rows[5]
            dv2 = wx * wx + wy * wy + wz * wz
            v_ro = -(wx * nx + wy * ny + wz * nz)
            rho_e = np.where(v_ro > 0.0, rho - v_ro * v_ro * self._inv_2a, rho)
        else:
            rho_e = rho
        fx, fy, fz = self._push_vector(rho_e, np.ones_like(rho_e, dtype=bool), nx, ny, nz, self._tangent, idx, ids,
                                       ux, uy, uz, self._dynamic)
        if not self._dynamic:
            return fx, fy, fz, n_active
        moving = dv2 > _EPS_V2
        ts = np.divide(-(dx * wx + dy * wy + dz * wz), dv2, out=np.zeros_like(dv2), where=moving)
        pm = moving & (ts > 0.0) & (ts < c.t_h_s)
        if not pm.any():
            return fx, fy, fz, n_active
        qx, qy, qz = dx + wx * ts, dy + wy * ts, dz + wz * ts
        dq = np.sqrt(qx * qx + qy * qy + qz * qz)
        rho_p = dq - rr + c.kappa_m_s * ts
        safe_q = dq > _EPS_M
        invq = np.divide(1.0, dq, out=np.zeros_like(dq), where=safe_q)
        mx = np.where(safe_q, qx * invq, nx)
        my = np.where(safe_q, qy * invq, ny)
        mz = np.where(safe_q, qz * invq, nz)
        qx_, qy_, qz_ = self._push_vector(rho_p, pm, mx, my, mz, self._tangent_pred, idx, ids, ux, uy, uz, True)
        return fx + qx_, fy + qy_, fz + qz_, n_active

    def _push_vector(self, rho: np.ndarray, use: np.ndarray, nx: np.ndarray, ny: np.ndarray, nz: np.ndarray,
                     latch: dict[str, Vec3], idx: np.ndarray, ids: tuple[str, ...], ux: float, uy: float,
                     uz: float, tangential: bool) -> Vec3:
        """Khatib magnitude on the clamped distance along n, plus the tangential term (one law, vectorised)."""
        c = self.cfg
        rp = np.maximum(rho, c.rho_min_m)
        act = use & (rp < c.rho_0_m)
        m = np.where(act, self._eta * (1.0 / rp - self._inv_rho0) / (rp * rp), 0.0)
        gx, gy, gz = nx, ny, nz
        if tangential:
            un = ux * nx + uy * ny + uz * nz
            sel = act & (un < 0.0)
            if sel.any():
                tx, ty, tz = self._tangents_vector(latch, idx, ids, sel, nx, ny, nz, ux, uy, uz, un)
                wt = np.where(sel, -un * c.k_t, 0.0)
                gx, gy, gz = gx + wt * tx, gy + wt * ty, gz + wt * tz
        return float((m * gx).sum()), float((m * gy).sum()), float((m * gz).sum())


# ---------------------------------------------------------------------- benchmark
def random_scene(n_obstacles: int, seed: int = 0) -> tuple[Vec3, Vec3, Obstacle, tuple[Obstacle, ...]]:
    """A seeded test scene: vehicle at the origin moving 2 m/s North-East, target 60 m away, obstacles
    uniform in a box of density ~1 per 400 m^3 (at least 60 x 60 x 20 m), radius 0.5-2 m, speed <= 0.9 m/s."""
    rng = np.random.default_rng(seed)
    vol = max(400.0 * n_obstacles, 60.0 * 60.0 * 20.0)
    side = math.sqrt(vol / 20.0)
    lo = np.array([-side / 2, -side / 2, -10.0])
    hi = np.array([side / 2, side / 2, 10.0])
    pos = rng.uniform(lo, hi, size=(n_obstacles, 3))
    vel = rng.uniform(-0.5, 0.5, size=(n_obstacles, 3))
    rad = rng.uniform(0.5, 2.0, size=n_obstacles)
    obs = tuple(Obstacle(f"o{i}", tuple(pos[i].tolist()), tuple(vel[i].tolist()), float(rad[i]))
                for i in range(n_obstacles))
    target = Obstacle("target", (42.0, 42.0, -2.0), (0.0, -0.3, 0.0), 0.0)
    return (0.0, 0.0, 0.0), (1.4, 1.4, 0.0), target, obs


def bench_apf_us(n_obstacles: int, repeats: int = 2000, *, packed: bool | None = None, seed: int = 0) -> float:
    """Median wall time of one `ApfPlanner.update` [us] on `random_scene(n_obstacles, seed)`.

    `packed` (default: when n >= 100) passes pre-built `ObstacleArrays`, as a caller with a large
    obstacle set should; the packing itself is not timed.
    """
    p, v, target, obs = random_scene(n_obstacles, seed)
    planner = ApfPlanner()
    if packed is None:
        packed = n_obstacles >= planner.numpy_min_obstacles
    world: Sequence[Obstacle] | ObstacleArrays = ObstacleArrays.from_obstacles(obs) if packed else obs
    clock = time.perf_counter_ns
    samples: list[float] = []
    for i in range(max(repeats, 1) + 20):
        t0 = clock()
        planner.update(0.02 * i, p, v, target, world)
        samples.append((clock() - t0) / 1000.0)
    return float(statistics.median(samples[20:]))
