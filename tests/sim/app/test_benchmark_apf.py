"""Tests of the avoidance planner's benchmark (sim/app/benchmarks/apf.py)."""

from __future__ import annotations

from sim.app.benchmarks.apf import bench_apf_us, random_scene


def test_bench_returns_a_positive_time() -> None:
    assert 0.0 < bench_apf_us(6, repeats=5) < 1e6
    assert 0.0 < bench_apf_us(150, repeats=5) < 1e6


def test_random_scene_is_seeded() -> None:
    a, b = random_scene(50, seed=4), random_scene(50, seed=4)
    assert a == b and len(a[3]) == 50
    assert random_scene(50, seed=5)[3] != a[3]


def test_planner_bench_times_every_slice_of_a_search() -> None:
    from sim.app.benchmarks.planner import bench_planner_us, trap_scene

    p50, p99 = bench_planner_us(1)
    assert 0.0 < p50 <= p99 < 1e6
    assert len(trap_scene(0, n_far=10)[2]) == 68 + 2 + 10
