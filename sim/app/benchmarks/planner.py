"""The local planner's benchmark: the wall time of one update's slice of a search (`pln_slice` units of work),
over whole searches on a seeded trap scene (a closed wall with one window, movers and 1,000 far obstacles)."""

from __future__ import annotations

import math
import time

import numpy as np

from fc.avoidance.arrays import ObstacleArrays
from fc.avoidance.config import ApfConfig
from fc.avoidance.layer import PlannerLayer
from fc.contracts.types import Obstacle, Vec3


def trap_scene(seed: int = 0, n_far: int = 1000) -> tuple[Vec3, Vec3, ObstacleArrays]:
    """Vehicle stuck 4 m before a closed wall (68 spheres r 2.5 m, one window 8 m left and 6 m up), target 20 m
    behind it, two movers crossing in front of the wall, and `n_far` seeded spheres 40-90 m away."""
    rng = np.random.default_rng(seed)
    obs: list[Obstacle] = []
    for e in range(-18, 19, 4):
        for d in range(0, -25, -4):
            if (e, d) not in ((-10, -16), (-6, -16)):
                obs.append(Obstacle(f"w{len(obs)}", (20.0, float(e), float(d)), (0.0, 0.0, 0.0), 2.5))
    obs.append(Obstacle("m1", (14.0, -10.0, -12.0), (0.0, 1.0, 0.0), 1.0))
    obs.append(Obstacle("m2", (12.0, 10.0, -8.0), (0.0, -1.0, 0.0), 1.0))
    for i in range(n_far):
        bearing, dist = rng.uniform(0.0, 2.0 * math.pi), rng.uniform(40.0, 90.0)
        obs.append(Obstacle(f"f{i}", (16.0 + dist * math.cos(bearing), dist * math.sin(bearing),
                                      float(rng.uniform(-20.0, -2.0))), (0.0, 0.0, 0.0), float(rng.uniform(0.5, 2.0))))
    return (16.0, 0.0, -10.0), (36.0, 0.0, -10.0), ObstacleArrays.from_obstacles(obs)


def bench_planner_us(searches: int = 3, seed: int = 0) -> tuple[float, float]:
    """(p50, p99) wall time [us] of one update's slice of the planner's work (the search's start included),
    over `searches` whole searches of the default budget on `trap_scene(seed)`."""
    p, goal, world = trap_scene(seed)
    cfg = ApfConfig()
    layer = PlannerLayer(cfg)
    box = ((-20.0, -22.0, -23.0), (50.0, 22.0, 1.0))
    clock = time.perf_counter_ns
    samples: list[float] = []
    dt = 1.0 / cfg.rate_hz
    t = 0.0
    for _ in range(max(searches, 1)):
        layer.reset()
        while True:  # hovering in front of the wall: the stuck monitor starts a search, sliced over the updates
            t += dt
            running = layer.search is not None
            t0 = clock()
            layer.goal(t, p, goal, (0.0, 0.0, 0.0), world, -2.0, box)
            us = (clock() - t0) / 1000.0
            if running or layer.search is not None:  # the update that starts it (culling, the scene) and the slices
                samples.append(us)
            if running and layer.search is None:  # that search is over (the replans that follow are the same work)
                break
    samples.sort()
    return samples[len(samples) // 2], samples[min(len(samples) - 1, int(0.99 * len(samples)))]


if __name__ == "__main__":
    print(bench_planner_us())
