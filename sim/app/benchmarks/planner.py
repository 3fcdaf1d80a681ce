"""The local planner's benchmark: the wall time of one control period's share of a search (`pln_slice` units of
work per avoidance update, spread over the control periods by `PlannerLayer.work`), and of the updates that start
one, over whole searches on a seeded trap scene (a closed wall with one window, movers and 1,000 far obstacles)."""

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


CONTROL_RATE_HZ = 500.0  # the flight controller's loop (FcConfig.control_rate_hz): periods per avoidance update


def planner_samples_us(searches: int = 3, seed: int = 0, *, ordered: bool = False) -> tuple[list[float], list[float]]:
    """(control-period slices, search-starting updates): wall times [us] over `searches` whole searches of the
    default budget on `trap_scene(seed)`, hovering in front of the wall (the stuck monitor starts each); a slice
    is one `work` call of a control period, as the flight controller makes them before each step's update (sorted;
    `ordered`: in the order they ran)."""
    p, goal, world = trap_scene(seed)
    cfg = ApfConfig()
    layer = PlannerLayer(cfg)
    periods = max(1, round(CONTROL_RATE_HZ / cfg.rate_hz))
    box = ((-20.0, -22.0, -23.0), (50.0, 22.0, 1.0))
    clock = time.perf_counter_ns
    slices: list[float] = []
    starts: list[float] = []
    dt = 1.0 / cfg.rate_hz
    t = 0.0
    for _ in range(max(searches, 1)):
        layer.reset()
        while True:
            t += dt
            running = layer.search is not None
            for _ in range(periods):
                t0 = clock()
                layer.work(periods)
                us = (clock() - t0) / 1000.0
                if running:
                    slices.append(us)
            t0 = clock()
            layer.goal(t, p, goal, (0.0, 0.0, 0.0), world, -2.0, box)
            us = (clock() - t0) / 1000.0
            if not running and layer.search is not None:
                starts.append(us)
            if running and layer.search is None:  # that search is over (the replans that follow are the same work)
                break
    return (slices, starts) if ordered else (sorted(slices), sorted(starts))


def _p(samples: list[float], q: float) -> float:
    return samples[min(len(samples) - 1, int(q * len(samples)))]


def bench_planner_us(searches: int = 3, seed: int = 0, repeats: int = 3) -> tuple[float, float]:
    """(p50, p99) wall time [us] of one control period's share of the planner's work, over `searches` whole
    searches of the default budget on `trap_scene(seed)` (`planner_samples_us`; the search-starting update is
    `bench_planner_start_us`). The searches are deterministic, so the k-th slice is the same work in every
    repeat: each slice counts at its fastest of `repeats` runs (a descheduled process, 4 ms ticks on the shared
    VM, would otherwise make the p99)."""
    runs = [planner_samples_us(searches, seed, ordered=True)[0] for _ in range(max(repeats, 1))]
    slices = sorted(min(ts) for ts in zip(*runs, strict=True))
    return _p(slices, 0.5), _p(slices, 0.99)


def bench_planner_start_us(searches: int = 3, seed: int = 0) -> tuple[float, float]:
    """(p50, max) wall time [us] of the avoidance update that starts a search (culling the obstacles, the scene)."""
    _, starts = planner_samples_us(searches, seed)
    return _p(starts, 0.5), starts[-1]


if __name__ == "__main__":
    print("slice p50/p99 us", bench_planner_us(), "start p50/max us", bench_planner_start_us())
