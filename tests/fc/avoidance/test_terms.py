"""Tests of the avoidance field's terms (fc/avoidance/terms.py, control.md 4.1-4.3), one behaviour each."""

from __future__ import annotations

import math

import pytest

from fc.avoidance.terms import (
    add_with_priority_m_s,
    attraction_m_s,
    braking_rho_m,
    closest_approach,
    goal_weight,
    khatib_gain_m_s,
    latched_tangent,
    repulsion_m_s,
    unit_e3_cross,
    unit_of,
)
from fc.contracts.types import ZERO3, Vec3


def test_unit_e3_cross_is_the_right_of_a_seen_from_above_and_east_when_vertical() -> None:
    assert unit_e3_cross(2.0, 0.0) == pytest.approx((0.0, 1.0, 0.0))  # North -> East
    assert unit_e3_cross(0.0, 3.0) == pytest.approx((-1.0, 0.0, 0.0))  # East -> South
    assert unit_e3_cross(0.0, 0.0) == (0.0, 1.0, 0.0)


def test_unit_of_normalises_or_leaves_the_fallback_to_the_caller() -> None:
    assert unit_of(3.0, 0.0, 4.0, 5.0) == pytest.approx((0.6, 0.0, 0.8))
    assert unit_of(0.0, 0.0, 0.0, 0.0) is None


def test_attraction_is_k_p_times_the_offset_and_matching_adds_the_target_velocity() -> None:
    assert attraction_m_s(0.25, 4.0, -2.0, 1.0, ZERO3) == (1.0, -0.5, 0.25)
    assert attraction_m_s(0.25, 4.0, -2.0, 1.0, (0.5, 0.0, -0.1)) == pytest.approx((1.5, -0.5, 0.15))


def test_goal_weight_fades_linearly_inside_rho_0() -> None:
    assert goal_weight(1.0, 5.0, 1.0 / 5.0) == pytest.approx(0.2)
    assert goal_weight(0.0, 5.0, 1.0 / 5.0) == 0.0
    assert goal_weight(5.0, 5.0, 1.0 / 5.0) == 1.0 and goal_weight(50.0, 5.0, 1.0 / 5.0) == 1.0


def test_braking_distance_shrinks_the_clearance_only_while_approaching() -> None:
    n = (1.0, 0.0, 0.0)  # the vehicle is North of the obstacle
    # closing at 2 m/s (w = v - v_ob points South, against n): rho - 4 / (2 * 4)
    assert braking_rho_m(3.0, -2.0, 0.0, 0.0, *n, 1.0 / 8.0) == pytest.approx(2.5)
    assert braking_rho_m(3.0, 2.0, 0.0, 0.0, *n, 1.0 / 8.0) == 3.0  # receding
    assert braking_rho_m(3.0, 0.0, 2.0, 0.0, *n, 1.0 / 8.0) == 3.0  # passing abeam


def test_khatib_gain_is_the_corrected_paper_magnitude_clamped_and_zero_beyond_rho_0() -> None:
    eta, rho_min, rho_0 = 4.0, 0.05, 5.0
    assert khatib_gain_m_s(2.0, eta, rho_min, rho_0, 1 / rho_0) == pytest.approx(4.0 * (0.5 - 0.2) / 4.0)
    # inside rho_min (and in collision) the clamped value
    clamped = khatib_gain_m_s(rho_min, eta, rho_min, rho_0, 1 / rho_0)
    assert khatib_gain_m_s(-1.0, eta, rho_min, rho_0, 1 / rho_0) == clamped
    assert khatib_gain_m_s(rho_0, eta, rho_min, rho_0, 1 / rho_0) is None
    # a zero gain is still active (the caller's latches depend on activity, not on the value)
    assert khatib_gain_m_s(1.0, 0.0, rho_min, rho_0, 1 / rho_0) == 0.0


def test_closest_approach_is_the_virtual_obstacle_with_a_time_penalty() -> None:
    # obstacle 10 m North, 1 m East of its line; relative velocity 2 m/s North (towards it)
    dp, w = (-10.0, -1.0, 0.0), (2.0, 0.0, 0.0)
    rho_p, qx, qy, qz, dq = closest_approach(*dp, *w, 4.0, 1.0, 0.5, 10.0)  # type: ignore[misc]
    assert (qx, qy, qz) == pytest.approx((0.0, -1.0, 0.0)) and dq == pytest.approx(1.0)
    assert rho_p == pytest.approx(1.0 - 1.0 + 0.5 * 5.0)  # t* = 5 s
    assert closest_approach(*dp, *w, 4.0, 1.0, 0.5, 4.0) is None  # beyond the horizon
    assert closest_approach(*dp, -2.0, 0.0, 0.0, 4.0, 1.0, 0.5, 10.0) is None  # receding
    assert closest_approach(*dp, 0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 10.0) is None  # no relative motion


def test_latched_tangent_follows_the_goal_on_the_tangent_plane_and_latches_when_short() -> None:
    latch: dict[str, Vec3] = {}
    n = (-1.0, 0.0, 0.0)  # obstacle North of the vehicle
    u = (math.sqrt(0.5), math.sqrt(0.5), 0.0)  # goal North-East
    un = u[0] * n[0] + u[1] * n[1]
    t = latched_tangent(latch, "o", *n, *u, un, 0.2)
    assert t == pytest.approx((0.0, 1.0, 0.0)) and latch["o"] == t
    # goal dead ahead: u - (u.n) n = 0, the latch is kept
    assert latched_tangent(latch, "o", *n, 1.0, 0.0, 0.0, -1.0, 0.2) == t
    # first time dead ahead: unit(e3 x n), to the right of n seen from above
    assert latched_tangent({}, "p", *n, 1.0, 0.0, 0.0, -1.0, 0.2) == pytest.approx((0.0, -1.0, 0.0))


def test_repulsion_adds_the_tangential_term_only_for_an_obstacle_ahead() -> None:
    n = (-1.0, 0.0, 0.0)
    ahead = (math.sqrt(0.5), math.sqrt(0.5), 0.0)  # u.n < 0
    behind = (-1.0, 0.0, 0.0)  # u.n > 0
    f = repulsion_m_s(2.0, *n, *ahead, 1.0, {}, "o", 0.2)
    assert f == pytest.approx((-2.0, 2.0 * math.sqrt(0.5), 0.0))  # m (n + k_t |u.n| t), t = East
    assert repulsion_m_s(2.0, *n, *behind, 1.0, {}, "o", 0.2) == (-2.0, 0.0, 0.0)
    assert repulsion_m_s(2.0, *n, *ahead, 1.0, None, "o", 0.2) == (-2.0, 0.0, 0.0)  # plain Khatib


def test_add_with_priority_shrinks_the_base_never_the_sidestep() -> None:
    # base 3 m/s North, sidestep 1 m/s East, limit 3 m/s: the base shrinks so that |k b + s| = 3
    vx, vy, vz = add_with_priority_m_s(3.0, 0.0, 0.0, 0.0, 1.0, 0.0, 3.0, 1.5)
    assert vy == 1.0 and math.hypot(vx, vy) == pytest.approx(3.0) and vz == 0.0
    # a sidestep alone beyond the limit is saturated itself; vertical clamped
    assert add_with_priority_m_s(1.0, 0.0, 1.0, 0.0, 4.0, 1.0, 3.0, 1.5) == pytest.approx((0.0, 3.0, 1.5))
    # within the limits: the plain sum
    assert add_with_priority_m_s(1.0, 0.0, 0.0, 0.0, 1.0, -0.5, 3.0, 1.5) == (1.0, 1.0, -0.5)
