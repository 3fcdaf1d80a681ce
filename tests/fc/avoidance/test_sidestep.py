"""Tests of the velocity-obstacle sidestep and brake (fc/avoidance/sidestep.py) on hand-built threats."""

from __future__ import annotations

import math

import pytest

from fc.avoidance.config import ApfConfig
from fc.avoidance.sidestep import Sidestep, Threat

CFG = ApfConfig()  # vo_t_h_s 4 s, vo_lag_s 1 s, vo_margin_m 0.5 m, vo_k 1, a_max 4 m/s^2


def _oncoming(east_m: float, radius_m: float = 2.0) -> Threat:
    # a sphere 8 m North of the vehicle, coming South at 2.5 m/s, its centre `east_m` East of the vehicle
    return ("o", -8.0, -east_m, 0.0, -2.5, 0.0, 0.0, radius_m + CFG.r_uav_m)


def test_an_oncoming_obstacle_is_sidestepped_across_its_path() -> None:
    # GIVEN a hovering vehicle and a sphere whose centre passes 0.5 m West
    side = Sidestep(CFG)
    side.threats.append(_oncoming(-0.5))
    v = side.apply(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    # THEN it steps East: R = 2.9 m, miss 0.5 m, closest approach 2.2 s after the 1 s lag
    assert v == pytest.approx((0.0, 2.4 / 2.2, 0.0))
    assert side.sides["o"] == pytest.approx((0.0, 1.0, 0.0))


def test_apply_consumes_the_threats() -> None:
    side = Sidestep(CFG)
    side.threats.append(_oncoming(-0.5))
    side.apply(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert side.threats == []
    assert side.apply(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0) == (0.3, 0.0, 0.0)


def test_head_on_uses_a_latched_horizontal_normal_of_the_relative_path() -> None:
    side = Sidestep(CFG)
    side.threats.append(_oncoming(0.0))
    v = side.apply(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert v[1] > 1.0 and v[0] == pytest.approx(0.0, abs=1e-12)
    # q ~ 0: unit(e3 x w) of the relative velocity w = (2.5, 0, 0) (the vehicle closing North): East
    assert side.sides["o"] == pytest.approx((0.0, 1.0, 0.0))
    side.reset()
    assert side.sides == {}


def test_a_wide_or_receding_obstacle_is_left_alone() -> None:
    side = Sidestep(CFG)
    side.threats.append(_oncoming(-3.5))  # miss 3.5 m > R = 2.9 m
    side.threats.append(("a", 3.0, 0.0, 0.0, -2.5, 0.0, 0.0, 0.9))  # South of the vehicle, leaving South
    assert side.apply(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2, 0.1, 0.0) == (0.2, 0.1, 0.0)
    assert side.sides == {}


def test_the_sidestep_keeps_priority_in_the_speed_limit() -> None:
    # commanded 3 m/s North (the limit) with an obstacle that needs a step East: the base shrinks, not the step
    side = Sidestep(CFG)
    side.threats.append(_oncoming(-0.5))
    v = side.apply(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0)
    assert math.hypot(v[0], v[1]) <= CFG.v_max_m_s + 1e-12 and v[1] > 0.5


def _v_stop_m_s(rho_m: float) -> float:
    a, lag = CFG.a_max_m_s2, CFG.vo_lag_s
    return a * (math.sqrt(lag * lag + 2.0 * rho_m / a) - lag)


def test_brake_caps_the_approach_speed_to_what_the_lag_and_a_max_can_stop() -> None:
    # GIVEN a hovering vehicle commanded 3 m/s North at a static sphere whose surface is 1 m ahead
    side = Sidestep(CFG)
    side.threats.append(("o", -3.4, 0.0, 0.0, 0.0, 0.0, 0.0, 2.4))
    v = side.apply(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0)
    # THEN it steps aside (head-on: East) and its speed at the sphere is what can still be stopped
    assert v[1] > 0.5 and v[0] == pytest.approx(_v_stop_m_s(1.0))


def test_brake_allows_what_a_receding_obstacle_opens() -> None:
    side = Sidestep(CFG)
    side.threats.append(("o", -3.4, 0.0, 0.0, 0.5, 0.0, 0.0, 2.4))  # moving North, away at 0.5 m/s
    v = side.apply(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0)
    assert v[0] == pytest.approx(_v_stop_m_s(1.0) + 0.5)


def test_prefilter_bounds_cover_the_lag_and_the_horizon() -> None:
    side = Sidestep(CFG)
    v_lim = math.hypot(CFG.v_max_m_s, CFG.vz_max_m_s)
    # 2 m/s for the 1 s lag, then at most v_lim for the remaining 3 s
    assert side.reach_m(2.0, 0.0, 0.0) == pytest.approx(2.0 + 3.0 * v_lim)
    assert side.cull_radius_m(0.0, 0.0) >= side.rho_brake_m
    # the brake acts only where the stoppable speed is below v_lim
    a, lag = CFG.a_max_m_s2, CFG.vo_lag_s
    assert a * (math.sqrt(lag * lag + 2.0 * side.rho_brake_m / a) - lag) == pytest.approx(v_lim)
