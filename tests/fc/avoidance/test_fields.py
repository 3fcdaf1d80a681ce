"""Tests of the field variants (fc/avoidance/fields.py), their composition table and the numpy scan
(fc/avoidance/arrays.py), which must give the float scan's result."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fc.avoidance.apf import COMPOSITIONS, ApfPlanner
from fc.avoidance.arrays import ArrayScan, ObstacleArrays
from fc.avoidance.config import ApfConfig
from fc.avoidance.fields import DynamicField, KhatibField
from fc.avoidance.layer import PlannerLayer
from fc.avoidance.sidestep import Sidestep
from sim.app.benchmarks.apf import random_scene

U_NORTH = (1.0, 0.0, 0.0)


def _contrib(field: KhatibField | DynamicField, dp: tuple[float, float, float], rr: float,
             w: tuple[float, float, float], u: tuple[float, float, float] = U_NORTH) -> tuple[float, float, float]:
    d = math.sqrt(dp[0] ** 2 + dp[1] ** 2 + dp[2] ** 2)
    return field.contribution("o", *dp, d, d - rr, rr, *w, w[0] ** 2 + w[1] ** 2 + w[2] ** 2, *u)


def test_the_composition_table_builds_each_variant_from_its_pieces() -> None:
    kh = COMPOSITIONS["khatib"](ApfConfig(variant="khatib"))
    assert isinstance(kh.field, KhatibField) and kh.sidestep is None and not kh.escape.enabled
    dyn = COMPOSITIONS["dynamic"](ApfConfig())
    assert isinstance(dyn.field, DynamicField) and isinstance(dyn.sidestep, Sidestep)
    assert isinstance(dyn.layer, PlannerLayer) and not dyn.escape.enabled  # the local planner replaces the escape
    assert COMPOSITIONS["dynamic"](ApfConfig(pln_nodes=0)).escape.enabled and kh.layer is None
    assert dyn.field.eta_m3_s == ApfConfig().vo_eta_m3_s  # with the sidestep the Khatib terms are a floor
    alone = COMPOSITIONS["dynamic"](ApfConfig(vo_t_h_s=0.0, escape_s=0.0))
    assert alone.sidestep is None and alone.field.eta_m3_s == ApfConfig().eta_m3_s and not alone.escape.enabled
    assert set(COMPOSITIONS) == {"khatib", "dynamic"}


def test_khatib_contribution_ignores_relative_velocity() -> None:
    field = KhatibField(ApfConfig(variant="khatib"), 4.0)
    dp = (-4.0, 0.0, 0.0)  # obstacle 4 m North
    assert _contrib(field, dp, 1.4, (0.0, 0.0, 0.0)) == _contrib(field, dp, 1.4, (3.0, 0.0, 0.0))
    assert _contrib(field, dp, 1.4, (0.0, 0.0, 0.0))[0] == pytest.approx(-4.0 * (1 / 2.6 - 1 / 5) / 2.6 ** 2)


def test_dynamic_contribution_grows_while_closing_and_feels_an_approach_beyond_rho_0() -> None:
    field = DynamicField(ApfConfig(vo_t_h_s=0.0), 4.0)
    dp = (-4.0, 0.5, 0.0)  # obstacle 4 m North, 0.5 m West
    still = _contrib(field, dp, 1.4, (0.0, 0.0, 0.0))
    closing = _contrib(field, dp, 1.4, (2.0, 0.0, 0.0))
    assert closing[0] < still[0] < 0.0
    far = (-9.4, 0.0, 0.0)  # clearance 8 m > rho_0, closing at 3 m/s: braking distance and prediction
    assert _contrib(field, far, 1.4, (0.0, 0.0, 0.0)) == (0.0, 0.0, 0.0)
    assert _contrib(field, far, 1.4, (3.0, 0.0, 0.0))[0] < 0.0


def test_dynamic_contribution_latches_a_tangent_per_obstacle_ahead() -> None:
    field = DynamicField(ApfConfig(vo_t_h_s=0.0), 4.0)
    _contrib(field, (-3.0, 0.0, 0.0), 1.4, (0.0, 0.0, 0.0))  # dead ahead: the first latch, unit(e3 x n)
    assert field.tangents["o"] == pytest.approx((0.0, -1.0, 0.0))
    field.reset()
    assert field.tangents == {} and field.tangents_pred == {}


@pytest.mark.parametrize("variant", ["dynamic", "khatib"])
@pytest.mark.parametrize("seed", range(6))
def test_array_scan_gives_the_float_scan_result_on_random_scenes(variant: str, seed: int) -> None:
    # GIVEN a random cloud and a vehicle moving inside it, near an obstacle
    cfg = ApfConfig(variant=variant, rho_0_m=8.0)  # type: ignore[arg-type]
    rng = np.random.default_rng(200 + seed)
    _, _, _, obstacles = random_scene(int(rng.integers(30, 300)), seed)
    c0 = np.array(obstacles[0].p_ned_m)
    floats, arrays = ApfPlanner(cfg), ApfPlanner(cfg)
    scan = ArrayScan(cfg, arrays.field, arrays.sidestep)
    packed = ObstacleArrays.from_obstacles(obstacles)
    acted = 0
    for _ in range(10):
        p = tuple((c0 + rng.uniform(-4.0, 4.0, 3)).tolist())
        v = tuple(rng.uniform(-2.0, 2.0, 3).tolist())
        e = np.array((40.0, 40.0, 0.0)) - p
        u = tuple((e / np.linalg.norm(e)).tolist())
        a = floats.field.scan(obstacles, *p, *v, *u, floats.sidestep)
        b = scan.scan(packed, *p, *v, *u)
        # THEN the same repulsion sum bit for bit and the same count; the clearance within rounding
        assert a[0:3] == b[0:3] and a[4] == b[4]
        assert b[3] == pytest.approx(a[3], abs=1e-9)
        acted += a[4] > 0
        if isinstance(floats.field, DynamicField):
            assert isinstance(arrays.field, DynamicField)
            assert floats.field.tangents == arrays.field.tangents
            assert floats.field.tangents_pred == arrays.field.tangents_pred
        if floats.sidestep is not None and arrays.sidestep is not None:
            c = (0.5, 0.5, 0.0)
            assert floats.sidestep.apply(*p, *v, *c) == arrays.sidestep.apply(*p, *v, *c)
            assert floats.sidestep.sides == arrays.sidestep.sides
    assert acted  # the scenes do exercise repulsion
