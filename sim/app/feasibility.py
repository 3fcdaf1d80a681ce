"""Offline feasibility proof of a mission: the local planner's time-expanded 3-D grid A* over the TRUE obstacle
motion of the whole mission (the world script), with a clearance margin, inside the fence and above the floor.

`prove(mission)` searches from the takeoff point at mission time 0 to the target's last position (its stop point
or its start if static), reached at a time after which no obstacle comes near it, and checks the path it found
against the world script sampled every 50 ms. Used by tests/sim/app/test_hard_missions.py on missions/hard-*.yaml.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from fc.avoidance.apf import FLOOR_ABOVE_GROUND_M
from fc.avoidance.planner import GridSearch, Movers, PlannerLimits, Scene, SearchStatus, Sphere
from fc.config.tree import load_config
from fc.contracts.mission_file import Mission, config_overrides
from fc.flight.geofence import Geofence
from gcs.world_script import WorldScript
from sim.app.simulate import nested

TRACK_DT_S = 0.2  # the obstacles' true positions are sampled this often [s]
CHECK_DT_S = 0.05  # the path found is checked against the world this often [s]
MOVED_M = 1e-6  # an obstacle that moves more than this over the mission is a mover [m]


class Proof(NamedTuple):
    """The verdict of `prove`."""

    feasible: bool  # a path reaching the goal condition, checked with at least `margin - lattice` clearance
    status: SearchStatus
    expanded: int
    arrival_s: float | None  # mission time the path ends at the target's last position [s]
    min_clearance_m: float | None  # the path's clearance to the true obstacles, sampled every CHECK_DT_S [m]


def _target_end(world: WorldScript, duration_s: float) -> tuple[float, float, float]:
    snap = world.snapshot(duration_s)
    assert snap.target is not None
    return snap.target.p_ned_m


def prove(mission: Mission, *, margin_m: float = 0.5, grid_m: float = 1.0, nodes: int = 200_000,
          weight: float = 8.0) -> Proof:
    """Search the mission's whole time span (see the module docstring); `weight` > 1 trades optimality for work
    (any path proves feasibility)."""
    world = WorldScript(mission)
    r_uav = mission.vehicle.radius_m
    duration = mission.duration_s
    n = math.ceil(duration / TRACK_DT_S) + 1
    snaps = [world.snapshot(k * TRACK_DT_S) for k in range(n)]
    first = snaps[0].obstacles
    moving = [any(math.dist(s.obstacles[i].p_ned_m, o.p_ned_m) > MOVED_M for s in snaps) for i, o in enumerate(first)]
    statics = tuple(Sphere(*o.p_ned_m, o.radius_m + r_uav) for o, m in zip(first, moving, strict=True) if not m)
    idx = [i for i, m in enumerate(moving) if m]
    movers = Movers(TRACK_DT_S, tuple(tuple(s.obstacles[i].p_ned_m for i in idx) for s in snaps),
                    tuple(first[i].radius_m + r_uav for i in idx))
    cfg = load_config(overrides=nested(list(config_overrides(mission))))
    spawn = mission.vehicle.spawn
    box = Geofence(cfg.fence).box_ned_m(spawn)
    lo, hi = box if box is not None else ((-1e4,) * 3, (1e4,) * 3)
    floor = spawn[2] - FLOOR_ABOVE_GROUND_M
    start = (spawn[0], spawn[1], spawn[2] - mission.vehicle.takeoff_alt_m)
    scene = Scene(start, _target_end(world, duration), (0.0, 0.0, 0.0), statics, movers,
                  (lo[0] + margin_m, lo[1] + margin_m, lo[2] + margin_m),
                  (hi[0] - margin_m, hi[1] - margin_m, min(hi[2] - margin_m, floor)))
    radius = max(math.dist(start[:2], scene.goal[:2]) + 20.0, 30.0)
    lim = PlannerLimits(grid_m=grid_m, margin_m=margin_m, horizon_s=duration, nodes=nodes, radius_m=radius,
                        weight=weight, k_dev_1_m=0.0)
    search = GridSearch(scene, lim)
    while search.step(10_000) is SearchStatus.SEARCHING:
        pass
    plan = search.plan
    if search.status is not SearchStatus.FOUND or plan is None:
        return Proof(False, search.status, search.expanded, None, None)
    worst = math.inf
    k_end = int(plan.end_s / CHECK_DT_S) + 1
    for k in range(k_end + 1):
        t = min(k * CHECK_DT_S, plan.end_s)
        p, _ = plan.at(t)
        for o in world.snapshot(t).obstacles:
            worst = min(worst, math.dist(p, o.p_ned_m) - o.radius_m - r_uav)
    ok = plan.end_s <= mission.success.capture_within_s and worst > 0.0
    return Proof(ok, search.status, search.expanded, plan.end_s, worst)
