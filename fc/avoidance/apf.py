"""`ApfPlanner`: the avoidance planner of control.md 4, composing a field variant, the sidestep and the escape.

The specification is fc/avoidance/README.md. Pure and deterministic: the output depends only on the sequence
of `update` arguments.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from fc.avoidance.arrays import ArrayScan, ObstacleArrays
from fc.avoidance.config import ApfConfig
from fc.avoidance.escape import LocalMinimumEscape
from fc.avoidance.fields import DynamicField, Field, KhatibField
from fc.avoidance.layer import PlannerLayer
from fc.avoidance.sidestep import Sidestep
from fc.avoidance.terms import EPS_M, floor_limit_m_s, full_speed_m_s, inside_exit_m_s, saturate_velocity
from fc.contracts.types import ZERO3, Obstacle, Vec3, fast_tuple

__all__ = ["FLOOR_ABOVE_GROUND_M", "NO_OBSTACLE_RHO_M", "ApfConfig", "ApfOutput", "ApfPlanner", "Composition",
           "ObstacleArrays"]

log = logging.getLogger(__name__)

NO_OBSTACLE_RHO_M = 1.0e6  # `min_rho_m` reported when no obstacle is seen (finite on purpose) [m]
FLOOR_ABOVE_GROUND_M = 2.0  # the field never pushes the vehicle down below this height over the ground [m]


class ApfOutput(NamedTuple):
    """One planner update (a per-update message: a NamedTuple, as fc.contracts.types' per-step messages)."""

    v_cmd_ned_m_s: Vec3  # velocity command, saturated [m/s], NED
    min_rho_m: float  # smallest surface clearance |p - c| - r - r_uav seen [m] (<= 0: collision)
    n_active: int  # obstacles with clearance below rho_0
    escaping: bool  # the local-minimum escape is running
    escapes: int  # local-minimum detections since construction / reset


class Composition(NamedTuple):
    """What one variant is made of."""

    field: Field
    sidestep: Sidestep | None  # None: the command is the saturated field
    escape: LocalMinimumEscape  # disabled where the variant has no escape (it still keeps the count)
    layer: PlannerLayer | None  # the local planner over the field (None: the field alone)


def _khatib(cfg: ApfConfig) -> Composition:
    """Plain Khatib: attraction and repulsion only."""
    return Composition(KhatibField(cfg, cfg.eta_m3_s), None, LocalMinimumEscape(cfg, enabled=False), None)


def _dynamic(cfg: ApfConfig) -> Composition:
    """The dynamic field; with the sidestep (vo_t_h_s > 0) its Khatib terms are a floor of gain vo_eta_m3_s; with
    the local planner (pln_nodes > 0) the planner replaces the timed escape."""
    sidestep = Sidestep(cfg) if cfg.vo_t_h_s > 0.0 else None
    eta = cfg.vo_eta_m3_s if sidestep is not None else cfg.eta_m3_s
    layer = PlannerLayer(cfg) if cfg.pln_nodes > 0 else None
    escape = LocalMinimumEscape(cfg, enabled=cfg.escape_s > 0.0 and layer is None)
    return Composition(DynamicField(cfg, eta), sidestep, escape, layer)


COMPOSITIONS: dict[str, Callable[[ApfConfig], Composition]] = {"khatib": _khatib, "dynamic": _dynamic}


class ApfPlanner:
    """The avoidance field with its little state (latched tangents and sidesteps, local-minimum escape).

    Obstacle sequences at least `numpy_min_obstacles` long (and every `ObstacleArrays`) take the numpy
    path (`ArrayScan`), shorter ones the field's float scan; both evaluate the same per-obstacle code.
    """

    def __init__(self, cfg: ApfConfig | None = None, *, numpy_min_obstacles: int = 100) -> None:
        self.cfg = cfg if cfg is not None else ApfConfig()
        self.cfg.validate()
        self.numpy_min_obstacles = numpy_min_obstacles
        self.field, self.sidestep, self.escape, self.layer = COMPOSITIONS[self.cfg.variant](self.cfg)
        self.arrays = ArrayScan(self.cfg, self.field, self.sidestep)

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget latches, detector timers, escape and the escape count."""
        self.field.reset()
        if self.sidestep is not None:
            self.sidestep.reset()
        self.arrays.reset()
        self.escape.reset()
        if self.layer is not None:
            self.layer.reset()
            self.layer.searches = 0

    @property
    def escapes(self) -> int:
        """Local-minimum detections (or, with the local planner, its searches) since construction or `reset`."""
        return self.escape.escapes + (self.layer.searches if self.layer is not None else 0)

    def carry_escapes(self, count: int) -> None:
        """Keep the escape count of a planner this one replaces (a parameter change)."""
        self.escape.escapes = count

    def work(self, periods: int) -> None:
        """Every control period: its share of a running local-planner search, `periods` control periods per
        update (`PlannerLayer.work`; nothing without the planner or a search). Without these calls each update
        does its whole slice, with them the same work is spread and the flight is the same."""
        if self.layer is not None:
            self.layer.work(periods)

    # ------------------------------------------------------------------ update
    def update(self, t_s: float, p_ned_m: Vec3, v_ned_m_s: Vec3, target: Obstacle | None,
               obstacles: Sequence[Obstacle] | ObstacleArrays, *, k_p_1_s: float | None = None,
               ground_z_ned_m: float | None = None, box_ned_m: tuple[Vec3, Vec3] | None = None) -> ApfOutput:
        """Velocity command [m/s] NED for the vehicle at `p_ned_m` [m] moving at `v_ned_m_s` [m/s].

        `target` None (or non-finite) holds position: zero attraction, repulsion still acts. `t_s` [s]
        drives the local-minimum timers; a time going backwards resets them. `k_p_1_s` [1/s] overrides
        the attraction gain for this call (e.g. a goto mode; None: `cfg.k_p_1_s`). Never returns NaN or
        Inf: a non-finite vehicle state gives a zero command.

        `ground_z_ned_m` (the home's z; None: unknown) sets a floor FLOOR_ABOVE_GROUND_M over it, or at the goal's
        height if that is lower (landing): repulsion and sidestep never push the vehicle below it (`floor_limit_m_s`).
        Inside an obstacle (clearance < 0) the command is the way out of it (`inside_exit_m_s`), bounded.
        `box_ned_m` (min, max corners [m] NED; None: unbounded) is where the local planner may plan (the fence).
        """
        c = self.cfg
        px, py, pz = p_ned_m
        vx, vy, vz = v_ned_m_s
        escape = self.escape
        if not math.isfinite(t_s + px + py + pz + vx + vy + vz):
            log.warning("apf: non-finite vehicle state, commanding zero velocity")
            return ApfOutput(ZERO3, NO_OBSTACLE_RHO_M, 0, False, escape.escapes)

        goal: Vec3 | None = None
        goal_v: Vec3 = ZERO3
        if target is not None:
            gp = target.p_ned_m
            if math.isfinite(gp[0] + gp[1] + gp[2]):
                goal = gp
                gv = target.v_ned_m_s
                if math.isfinite(gv[0] + gv[1] + gv[2]):
                    goal_v = gv
        escaping = escape.update(t_s, px, py, pz, vx, vy, vz, goal)
        if escaping and escape.subgoal is not None:
            goal, goal_v = escape.subgoal, ZERO3
        layer = self.layer
        if layer is not None:
            lg = layer.goal(t_s, p_ned_m, goal, goal_v, obstacles, self._floor_z(ground_z_ned_m, goal), box_ned_m)
            if lg is not None:
                escaping = lg.planning
                goal, goal_v = lg.p_ned_m, lg.v_ned_m_s
                if lg.k_p_1_s is not None:
                    k_p_1_s = lg.k_p_1_s if k_p_1_s is None or not k_p_1_s > lg.k_p_1_s else k_p_1_s

        field = self.field
        if goal is None:
            ax = ay = az = ux = uy = uz = 0.0
            w_g = 1.0
        else:
            ex, ey, ez = goal[0] - px, goal[1] - py, goal[2] - pz
            dist = math.sqrt(ex * ex + ey * ey + ez * ez)
            k_p = c.k_p_1_s if k_p_1_s is None or not math.isfinite(k_p_1_s) else k_p_1_s
            ax, ay, az, w_g = field.goal_terms(k_p, ex, ey, ez, dist, goal_v)
            if dist > EPS_M:
                ux, uy, uz = ex / dist, ey / dist, ez / dist
            else:
                ux = uy = uz = 0.0

        sidestep = self.sidestep
        if isinstance(obstacles, ObstacleArrays):
            fx, fy, fz, min_rho, n_active = self.arrays.scan(obstacles, px, py, pz, vx, vy, vz, ux, uy, uz)
        elif len(obstacles) >= self.numpy_min_obstacles:
            arr = self.arrays.packed(obstacles)
            fx, fy, fz, min_rho, n_active = self.arrays.scan(arr, px, py, pz, vx, vy, vz, ux, uy, uz)
        else:
            fx, fy, fz, min_rho, n_active = field.scan(obstacles, px, py, pz, vx, vy, vz, ux, uy, uz, sidestep)

        floor_z = self._floor_z(ground_z_ned_m, goal)
        if min_rho < 0.0:  # inside an obstacle (a collision): out of it the shortest free way, nothing else
            if sidestep is not None:
                sidestep.discard()
            cx, cy, cz = self._way_out(obstacles, px, py, pz, ux, uy, floor_z)
        else:
            cx, cy, cz = saturate_velocity(ax + w_g * fx, ay + w_g * fy, az + w_g * fz, c.v_max_m_s, c.vz_max_m_s)
            if sidestep is not None:
                cx, cy, cz = sidestep.apply(px, py, pz, vx, vy, vz, cx, cy, cz)
                if layer is not None:
                    layer.note_command(v_ned_m_s, (cx, cy, cz), sidestep.last_threats)
            if floor_z is not None:
                cz = floor_limit_m_s(cz, pz, floor_z, az)
        if not math.isfinite(cx + cy + cz):
            log.warning("apf: non-finite command (bad obstacle data?), commanding zero velocity")
            cx = cy = cz = 0.0
        if not min_rho < NO_OBSTACLE_RHO_M:
            min_rho = NO_OBSTACLE_RHO_M
        return fast_tuple(ApfOutput, ((cx, cy, cz), min_rho, n_active, escaping, self.escapes))

    @staticmethod
    def _floor_z(ground_z_ned_m: float | None, goal: Vec3 | None) -> float | None:
        """FLOOR_ABOVE_GROUND_M over the ground, or the goal's height if that is lower (landing); None: unknown."""
        if ground_z_ned_m is None or not math.isfinite(ground_z_ned_m):
            return None
        floor_z = ground_z_ned_m - FLOOR_ABOVE_GROUND_M
        if goal is not None and goal[2] > floor_z:  # a goal lower than that (landing): the floor is the goal's
            floor_z = goal[2]
        return floor_z

    def _way_out(self, obstacles: Sequence[Obstacle] | ObstacleArrays, px: float, py: float, pz: float,
                 ux: float, uy: float, floor_z: float | None) -> Vec3:
        """The command out of every obstacle the vehicle is in: the sum of their shortest free exits weighted by
        depth, at the largest speed within the limits along it (the slow path: collisions only)."""
        c = self.cfg
        r_uav = c.r_uav_m
        if isinstance(obstacles, ObstacleArrays):
            d = obstacles.data
            dp = np.array((px, py, pz))[:, None] - d[0:3]
            inside = (np.sqrt((dp * dp).sum(axis=0)) < d[6] + r_uav).nonzero()[0]
            spheres = [(float(d[0, i]), float(d[1, i]), float(d[2, i]), float(d[6, i])) for i in inside.tolist()]
        else:
            spheres = [(*o.p_ned_m, o.radius_m) for o in obstacles]
        sx = sy = sz = 0.0
        for ox, oy, oz, r in spheres:
            ex, ey, ez, depth = inside_exit_m_s(px - ox, py - oy, pz - oz, r + r_uav, ux, uy, pz, floor_z,
                                                c.v_max_m_s, c.vz_max_m_s)
            if depth > 0.0:
                sx, sy, sz = sx + depth * ex, sy + depth * ey, sz + depth * ez
        return full_speed_m_s(sx, sy, sz, c.v_max_m_s, c.vz_max_m_s)
