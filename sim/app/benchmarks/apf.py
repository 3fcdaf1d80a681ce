"""The avoidance planner's benchmark: seeded random scenes and the median wall time of one update."""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Sequence

import numpy as np

from fc.avoidance.apf import ApfConfig, ApfPlanner, ObstacleArrays
from fc.contracts.types import Obstacle, Vec3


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
    # the field's update with the local planner's per-update checks; its search slices are `planner_us`
    # (sim/app/benchmarks/planner.py): the vehicle here never moves, so the stuck monitor is held off
    planner = ApfPlanner(ApfConfig(pln_stuck_s=120.0))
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
