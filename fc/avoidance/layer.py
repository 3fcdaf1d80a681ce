"""`PlannerLayer`: when the field is stuck or a gap is predicted to close, a bounded grid search whose plan the
field then tracks as a moving intermediate goal (a carrot). Pure.

The field keeps flying while a search runs (`pln_slice` units of work per avoidance update, `pln_nodes` expansions
per search), spread over the control periods by `work` (the rest, if a period's calls fell short, at the update).
The specification (triggers, carrot, replanning, memory) is fc/avoidance/README.md.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Sequence
from enum import Enum
from typing import NamedTuple

import numpy as np

from fc.avoidance.arrays import ObstacleArrays
from fc.avoidance.config import ApfConfig
from fc.avoidance.planner import MEMORY_CELLS as MEMORY_CELLS  # the memory lives with the search (compiled)
from fc.avoidance.planner import GridSearch, Movers, Plan, PlannerLimits, Scene, SearchStatus, Sphere, VisitMemory
from fc.contracts.types import Obstacle, Vec3

log = logging.getLogger(__name__)

STATIC_SPEED_M_S = 0.05  # an obstacle slower than this is planned round as static [m/s]
NO_BOX_M = 1.0e4  # a box side that is not fenced [m]
CARROT_LEAD_S = 0.5  # the carrot is this far ahead along the plan [s]
PLAN_HOLD_S = 1.0  # a plan is kept this long after its end [s]
CLOSING_SPARE_M = 0.15  # a predicted miss this close to contact is a closing gap [m]
FOLLOW_NEAR_M = 3.0  # a search starting this close to the goal keeps near it ...
FOLLOW_K_DEV_1_M = 1.0  # ... at this cost per second per metre from it [1/m], on a lattice of half the step
FOLLOW_RADIUS_M = 8.0  # ... within this of the vehicle, plus what the goal travels over the horizon [m] ...
FOLLOW_NODES = 1500  # ... with at most this many expansions, ...
FOLLOW_BAND_M = 1.6  # ... every node within this of the goal (or of the start's distance to it, if farther) [m],
# the goal predicted at its velocity over the whole horizon; such a search that does not reach leaves it to the field;
# its plan is tracked as an offset from the goal (`_follow_carrot`), its velocity a secant over
FOLLOW_SECANT_S = 0.5  # [s]
WALL_EXTRA_M = 1.0  # a wall is looked for this far beyond the stopping reach along the goal line [m]


class PlanMode(Enum):
    """What the layer does this update."""

    FIELD = "field"  # the field alone, towards the real goal
    SEARCHING = "searching"  # the field alone while the first search runs (holding where it started, if closing)
    TRACKING = "tracking"  # the field towards the plan's carrot (a replan may run meanwhile)


class Trigger(Enum):
    """Why a search started."""

    STUCK = "stuck"  # no progress towards the goal
    CLOSING = "closing"  # the command is predicted to run into a mover
    BLOCKED = "blocked"  # a wall of static spheres stands across the goal line within the stopping reach
    REPLAN = "replan"  # the plan is being tracked and gets refreshed


class LayerGoal(NamedTuple):
    """The goal the field flies to this update."""

    p_ned_m: Vec3
    v_ned_m_s: Vec3
    k_p_1_s: float | None  # None: the caller's gain
    planning: bool  # a plan is tracked or searched for


def limits_from(cfg: ApfConfig) -> PlannerLimits:
    """The search's grid and limits from the avoidance parameters."""
    return PlannerLimits(grid_m=cfg.pln_grid_m, v_xy_m_s=min(cfg.pln_speed_m_s, cfg.v_max_m_s),
                         v_z_m_s=min(0.8 * cfg.vz_max_m_s, cfg.pln_speed_m_s), wait_s=0.4,
                         margin_m=cfg.pln_margin_m, horizon_s=cfg.pln_horizon_s, nodes=int(cfg.pln_nodes),
                         radius_m=cfg.pln_radius_m, goal_tol_m=1.0, weight=2.0, k_dev_1_m=0.0)


def spheres_near(obstacles: Sequence[Obstacle] | ObstacleArrays, p: Vec3, reach_m: float, horizon_s: float,
                 r_uav_m: float) -> tuple[list[Sphere], list[tuple[Vec3, Vec3, float]]]:
    """Static spheres and movers (centre, velocity, r + r_uav) that can come within `reach_m` of p within the
    horizon; non-finite rows are left out."""
    if isinstance(obstacles, ObstacleArrays):
        d = obstacles.data
    else:
        d = ObstacleArrays.from_obstacles(list(obstacles)).data if len(obstacles) else np.empty((7, 0))
    if d.shape[1] == 0:
        return [], []
    speed = np.sqrt((d[3:6] * d[3:6]).sum(axis=0))
    dist = np.sqrt(((d[0:3] - np.array(p)[:, None]) ** 2).sum(axis=0))
    keep = (dist - d[6] - speed * horizon_s < reach_m) & np.isfinite(speed)
    statics: list[Sphere] = []
    movers: list[tuple[Vec3, Vec3, float]] = []
    for x, y, z, vx, vy, vz, r, s in np.vstack((d, speed[None, :]))[:, keep].T.tolist():
        if s < STATIC_SPEED_M_S:
            statics.append(Sphere(x, y, z, r + r_uav_m))
        else:
            movers.append(((x, y, z), (vx, vy, vz), r + r_uav_m))
    return statics, movers


def _miss2(dx: float, dy: float, dz: float, wx: float, wy: float, wz: float, t_s: float) -> float:
    """Squared closest distance of d + w t over t in [0, t_s]."""
    w2 = wx * wx + wy * wy + wz * wz
    ts = -(dx * wx + dy * wy + dz * wz) / w2 if w2 > 1e-9 else 0.0
    ts = min(max(ts, 0.0), t_s)
    qx, qy, qz = dx + wx * ts, dy + wy * ts, dz + wz * ts
    return qx * qx + qy * qy + qz * qz


class PlannerLayer:
    """Stuck and closing triggers, the incremental search, the tracked plan and the visited-places memory."""

    def __init__(self, cfg: ApfConfig) -> None:
        self.cfg = cfg
        self.lim = limits_from(cfg)
        self.enabled = cfg.pln_nodes > 0
        self.memory = VisitMemory(cfg.pln_mem_s)
        self.searches = 0  # searches started since construction / reset
        self._dt_s = 1.0 / cfg.rate_hz
        self.reset()

    def reset(self) -> None:
        self.mode = PlanMode.FIELD
        self.search: GridSearch | None = None
        self._search_t0 = 0.0
        self._search_movers = self._planned_movers = False
        self._search_follow = False
        self._hold_p: Vec3 | None = None  # where the field holds while the first search of a closing gap runs
        self._search_goal: Vec3 = (0.0, 0.0, 0.0)
        self._planned_goal: Vec3 = (0.0, 0.0, 0.0)
        self._search_goal_v: Vec3 = (0.0, 0.0, 0.0)
        self._planned_goal_v: Vec3 | None = None  # a follow plan's goal velocity (None: the plan is not a follow dodge)
        self.plan: Plan | None = None
        self._plan_t0 = 0.0
        self._closing = False
        self._blocked = False
        self._wall_t = -math.inf  # when a wall ahead was last left to the field (movers near) [s]
        self._goal_u: Vec3 | None = None  # unit vector to the real goal this update (None: none, or at it)
        self._last_t: float | None = None
        self._anchor_t: float | None = None
        self._anchor_d = 0.0
        self._slice_done = 0  # units of the running search done since the last update (by `work`)
        self._slice_calls = 0  # `work` calls since the last update
        self.memory.reset()

    # ------------------------------------------------------------------ triggers
    def _stuck(self, t: float, dist: float) -> bool:
        """No progress of lm_progress_m towards the goal in pln_stuck_s, farther than rho_0 from it."""
        c = self.cfg
        if dist <= c.rho_0_m:
            self._anchor_t = None
            return False
        if self._anchor_t is None or dist < self._anchor_d - c.lm_progress_m:
            self._anchor_t, self._anchor_d = t, dist
            return False
        return t - self._anchor_t >= c.pln_stuck_s

    def note_command(self, v: Vec3, cmd: Vec3, threats: Sequence[tuple[str, float, float, float, float, float, float,
                                                                          float]]) -> None:
        """After the field's command: flag a closing gap if the vehicle, keeping its velocity `v` for the response
        lag vo_lag_s and flying `cmd` after it (the sidestep's own prediction) up to pln_ttc_s, runs into a moving
        threat (the sidestep's list: id, p - c, v_ob, r + r_uav) closer than CLOSING_SPARE_M: the sidestep and the
        brake could not open that miss."""
        if not self.enabled:
            return
        horizon = self.cfg.pln_ttc_s
        lag = min(self.cfg.vo_lag_s, horizon)
        closing = False
        spare = CLOSING_SPARE_M
        vx, vy, vz = v
        cx, cy, cz = cmd
        for _, dx, dy, dz, ovx, ovy, ovz, rr in threats:
            if ovx * ovx + ovy * ovy + ovz * ovz < STATIC_SPEED_M_S * STATIC_SPEED_M_S:
                continue
            rs2 = (rr + spare) * (rr + spare)
            if _miss2(dx, dy, dz, vx - ovx, vy - ovy, vz - ovz, lag) < rs2:
                closing = True
                break
            ex, ey, ez = dx + (vx - ovx) * lag, dy + (vy - ovy) * lag, dz + (vz - ovz) * lag
            if _miss2(ex, ey, ez, cx - ovx, cy - ovy, cz - ovz, horizon - lag) < rs2:
                closing = True
                break
        self._closing = closing
        u = self._goal_u
        self._blocked = (u is not None and self.mode is PlanMode.FIELD and self.search is None
                         and self._wall_ahead(u, math.sqrt(vx * vx + vy * vy + vz * vz), threats))

    def _wall_ahead(self, u: Vec3, speed: float, threats: Sequence[tuple[str, float, float, float, float, float,
                                                                          float, float]]) -> bool:
        """A wall of static spheres across the goal line: a static threat whose sphere (r + r_uav + pln_margin)
        the line from the vehicle along `u` enters within the stopping reach (the speed kept for vo_lag_s, then
        braking at a_max, plus WALL_EXTRA_M), and a second static threat too close to it to pass between (centres
        nearer than their r + r_uav plus twice pln_margin). A lone sphere, or spheres the vehicle can fly between,
        are the field's (its tangential term goes round them)."""
        c = self.cfg
        m = c.pln_margin_m
        reach = speed * c.vo_lag_s + speed * speed / (2.0 * c.a_max_m_s2) + m + WALL_EXTRA_M
        ux, uy, uz = u
        s2 = STATIC_SPEED_M_S * STATIC_SPEED_M_S
        for i, (_, dx, dy, dz, ovx, ovy, ovz, rr) in enumerate(threats):
            if ovx * ovx + ovy * ovy + ovz * ovz >= s2:
                continue
            along = -(dx * ux + dy * uy + dz * uz)  # the centre's distance along the goal line
            if along <= 0.0:
                continue
            perp2 = dx * dx + dy * dy + dz * dz - along * along
            ri = rr + m
            if perp2 >= ri * ri or along - math.sqrt(ri * ri - perp2) > reach:
                continue
            for j, (_, ex, ey, ez, wvx, wvy, wvz, rj) in enumerate(threats):
                if j == i or wvx * wvx + wvy * wvy + wvz * wvz >= s2:
                    continue
                gap = rr + rj + 2.0 * m
                if (dx - ex) ** 2 + (dy - ey) ** 2 + (dz - ez) ** 2 < gap * gap:
                    return True
        return False

    # ------------------------------------------------------------------ work
    def work(self, periods: int) -> None:
        """One control period's share of the running search's slice, `periods` control periods per avoidance update:
        the k-th call since the update brings the units done to pln_slice * k // periods (exact integer carry, so
        the slice is the same total by the next update, whichever way it is cut); calls beyond `periods` do
        nothing. A search is not split-sensitive (one unit is one expansion or one sphere indexed), so it reaches
        the same node by the same update as when the update did the whole slice."""
        search = self.search
        if search is None or periods < 1 or self._slice_calls >= periods:
            return
        self._slice_calls += 1
        target = int(self.cfg.pln_slice) * self._slice_calls // periods
        n = target - self._slice_done
        if n > 0:
            self._slice_done = target
            search.step(n)

    # ------------------------------------------------------------------ update
    def goal(self, t: float, p: Vec3, goal: Vec3 | None, goal_v: Vec3,
             obstacles: Sequence[Obstacle] | ObstacleArrays, floor_z: float | None,
             box: tuple[Vec3, Vec3] | None) -> LayerGoal | None:
        """The goal for the field this update (None: the real goal, nothing planned)."""
        if not self.enabled:
            return None
        if self._last_t is not None and t < self._last_t:
            self.reset()
        self._last_t = t
        if goal is None:
            self.mode, self.search, self.plan, self._anchor_t = PlanMode.FIELD, None, None, None
            self._goal_u = None
            return None
        self.memory.visit(p, self._dt_s)
        dist = math.dist(p, goal)
        far = dist > FOLLOW_NEAR_M
        self._goal_u = (((goal[0] - p[0]) / dist, (goal[1] - p[1]) / dist, (goal[2] - p[2]) / dist)
                        if far and math.isfinite(dist) else None)
        stuck = self._stuck(t, dist)
        closing, self._closing = self._closing, False
        # a wall ahead: plan (holding) before the field runs into it, at most once per pln_stuck_s of searches
        blocked, self._blocked = self._blocked and far and t - self._wall_t >= self.cfg.pln_stuck_s and (
            self.searches == 0 or t - self._search_t0 >= self.cfg.pln_stuck_s), False
        if blocked and self.search is None and self.mode is PlanMode.FIELD and not (stuck or closing):
            # a wall with movers near is the mover classes' (the closing trigger waits for them): not planned here
            _, movers = spheres_near(obstacles, p, self.lim.radius_m + self.lim.grid_m, self.lim.horizon_s,
                                     self.cfg.r_uav_m)
            if movers:
                blocked, self._wall_t = False, t
        started = False  # the update that starts a search (culling the obstacles, the scene) does no slice
        if self.search is None:
            if self.mode is PlanMode.FIELD and (stuck or closing or blocked):
                why = Trigger.STUCK if stuck else Trigger.CLOSING if closing else Trigger.BLOCKED
                self._start(t, p, goal, goal_v, obstacles, floor_z, box, why)
                started = True
            elif self.mode is PlanMode.TRACKING and (closing or (t - self._search_t0 >= self.cfg.pln_replan_s
                                                                 and self._stale(t, p, goal))):
                self._start(t, p, goal, goal_v, obstacles, floor_z, box, Trigger.REPLAN)
                started = True
        if self.search is not None and not started:
            self._advance()
        self._slice_done = self._slice_calls = 0
        plan = self.plan
        if self.mode is PlanMode.TRACKING and plan is not None:
            tp = t - self._plan_t0
            done = tp >= plan.end_s and plan.reached and dist <= self.lim.goal_tol_m + self.lim.grid_m
            if done or (tp > plan.end_s + PLAN_HOLD_S and self.search is None):
                self.search = None
                self.mode, self.plan, self._anchor_t = PlanMode.FIELD, None, None
                return None
            if self._planned_goal_v is not None:
                carrot, v = self._follow_carrot(plan, tp + CARROT_LEAD_S, goal, goal_v)
            else:
                carrot, v = plan.at(tp + CARROT_LEAD_S)
            return LayerGoal(carrot, v, self.cfg.pln_kp_1_s, True)
        if self.mode is not PlanMode.SEARCHING:
            return None
        hold = self._hold_p
        return LayerGoal(goal, goal_v, None, True) if hold is None else LayerGoal(hold, (0.0, 0.0, 0.0), None, True)

    def _follow_offset(self, plan: Plan, tl: float) -> Vec3:
        """A follow plan's offset at plan time tl from the goal it was planned for (predicted at its velocity)."""
        (x, y, z), _ = plan.at(tl)
        g, gv = self._planned_goal, self._planned_goal_v
        assert gv is not None
        tc = min(max(tl, 0.0), self.lim.horizon_s)
        return x - g[0] - gv[0] * tc, y - g[1] - gv[1] * tc, z - g[2] - gv[2] * tc

    def _follow_carrot(self, plan: Plan, tl: float, goal: Vec3, goal_v: Vec3) -> tuple[Vec3, Vec3]:
        """A follow dodge is an offset from the goal: the plan's offset from its predicted goal, added to the goal now
        (where the target really is, if it turned or stopped) at the carrot's lead, with the goal's velocity plus
        the offset's, as a secant over FOLLOW_SECANT_S (the lattice's moves and waits would make it jump)."""
        ox, oy, oz = self._follow_offset(plan, tl)
        h = 0.5 * FOLLOW_SECANT_S
        ax, ay, az = self._follow_offset(plan, tl - h)
        bx, by, bz = self._follow_offset(plan, tl + h)
        lead = CARROT_LEAD_S
        p = (goal[0] + goal_v[0] * lead + ox, goal[1] + goal_v[1] * lead + oy, goal[2] + goal_v[2] * lead + oz)
        k = 1.0 / FOLLOW_SECANT_S
        return p, (goal_v[0] + k * (bx - ax), goal_v[1] + k * (by - ay), goal_v[2] + k * (bz - az))

    def _stale(self, t: float, p: Vec3, goal: Vec3) -> bool:
        """The tracked plan needs a replan: it is partial, movers were near when it was made, the goal has moved
        or the vehicle is off it (a plan round static obstacles to a still goal is kept as it is)."""
        plan = self.plan
        if plan is None or not plan.reached or self._planned_movers:
            return True
        grid = self.lim.grid_m
        if math.dist(goal, self._planned_goal) > grid:
            return True
        on_plan, _ = plan.at(t - self._plan_t0)
        return math.dist(p, on_plan) > 2.0 * grid

    def _start(self, t: float, p: Vec3, goal: Vec3, goal_v: Vec3, obstacles: Sequence[Obstacle] | ObstacleArrays,
               floor_z: float | None, box: tuple[Vec3, Vec3] | None, why: Trigger) -> None:
        lim = self.lim
        c = self.cfg
        reach = lim.radius_m + lim.grid_m
        statics, movers = spheres_near(obstacles, p, reach, lim.horizon_s, c.r_uav_m)
        lo, hi = box if box is not None else ((-NO_BOX_M,) * 3, (NO_BOX_M,) * 3)
        m = lim.margin_m
        z_hi = hi[2] - m
        if floor_z is not None:
            z_hi = min(z_hi, max(floor_z, p[2]))
        d_goal = math.dist(p, goal)
        follow = d_goal <= FOLLOW_NEAR_M
        scene = Scene(p, goal, goal_v, tuple(statics), Movers.constant_velocity(movers, lim.horizon_s, 0.2),
                      (lo[0] + m, lo[1] + m, lo[2] + m), (hi[0] - m, hi[1] - m, z_hi),
                      goal_horizon_s=lim.horizon_s if follow else 2.0)
        if follow:  # a dodge while following: near the goal (within the band, moving with it), on a finer lattice
            radius = min(lim.radius_m, FOLLOW_RADIUS_M + math.hypot(*goal_v) * lim.horizon_s)
            lim = dataclasses.replace(lim, k_dev_1_m=FOLLOW_K_DEV_1_M, grid_m=0.5 * lim.grid_m,
                                      wait_s=0.5 * lim.wait_s, radius_m=radius,
                                      nodes=min(lim.nodes, FOLLOW_NODES), band_m=max(FOLLOW_BAND_M, d_goal))
        self._search_follow = follow
        self.search = GridSearch(scene, lim, self.memory)
        self._search_t0 = t
        self._search_movers, self._search_goal, self._search_goal_v = bool(movers), goal, goal_v
        self.searches += 1
        if self.mode is PlanMode.FIELD:
            self.mode = PlanMode.SEARCHING
            # a gap closing far from the goal: wait (hold here) while the search runs, instead of flying on into it
            self._hold_p = p if why in (Trigger.CLOSING, Trigger.BLOCKED) and not follow else None
        log.info("apf: plan search %d at t=%.2f s (%s): %d statics, %d movers", self.searches, t, why.value,
                 len(statics), len(movers))

    def _advance(self) -> None:
        search = self.search
        assert search is not None
        status = search.step(int(self.cfg.pln_slice) - self._slice_done)  # what `work` left of the slice
        if status is SearchStatus.SEARCHING:
            return
        self.search = None
        new = search.plan
        if new is not None and self._search_follow and not new.reached:
            new = None  # a dodge that cannot keep the band: the field's (it keeps the band where the plan cannot)
        if new is not None and (new.reached or self.plan is None or not self.plan.reached):
            self.plan, self._plan_t0, self.mode = new, self._search_t0, PlanMode.TRACKING
            self._planned_movers, self._planned_goal = self._search_movers, self._search_goal
            self._planned_goal_v = self._search_goal_v if self._search_follow else None
        elif self.mode is PlanMode.SEARCHING:
            self.mode, self._anchor_t = PlanMode.FIELD, None
        log.debug("apf: search %s after %d expansions", status.value, search.expanded)
