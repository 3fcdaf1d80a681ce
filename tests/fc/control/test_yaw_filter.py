"""The yaw reference filter: a constant command passes unchanged, a step or a spin is turned at a bounded rate."""

import math

import pytest

from fc.config.tree import load_config
from fc.contracts.geometry import quat_from_euler, wrap_pi
from fc.contracts.types import Reference, VehicleState
from fc.control.attitude import (
    YAW_ACCEL_MAX_RAD_S2,
    YAW_LEASH_RAD,
    YAW_RATE_MAX_RAD_S,
    YAW_WN_RAD_S,
    YawFilter,
)
from fc.control.cascade import Cascade

DT = 0.002


def yaw_filter(x0=0.0):
    f = YawFilter(YAW_WN_RAD_S, YAW_ACCEL_MAX_RAD_S2, YAW_RATE_MAX_RAD_S, YAW_LEASH_RAD, DT)
    f.reset(x0)
    return f


@pytest.mark.parametrize("u", (0.0, 0.3, -2.5, 7.0, 1e6))
def test_constant_command_at_rest_passes_through_bit_for_bit(u):
    f = yaw_filter(u)
    for _ in range(1000):
        assert f.update(u, u + 0.2) == u
    assert f.x_dot == 0.0 and f.x_ddot == 0.0


@pytest.mark.parametrize("u", (math.pi, -math.pi, 3.0, -3.0, 0.5))
def test_step_turns_within_rate_and_acceleration_limits_and_settles(u):
    f = yaw_filter()
    worst_overshoot = 0.0
    way = math.copysign(1.0, wrap_pi(u))  # the short way (+pi for a half turn: wrap_pi's range is (-pi, pi])
    for _ in range(round(8.0 / DT)):
        x = f.update(u, f.x)  # the vehicle follows exactly: the leash never acts
        assert abs(f.x_dot) <= YAW_RATE_MAX_RAD_S
        assert abs(f.x_ddot) <= YAW_ACCEL_MAX_RAD_S2
        worst_overshoot = max(worst_overshoot, -wrap_pi(u - x) * way)
    assert abs(wrap_pi(u - f.x)) < 1e-3
    assert worst_overshoot < 0.05


def test_turns_the_short_way_round():
    f = yaw_filter(3.0)
    for _ in range(100):
        f.update(-3.0, f.x)
    assert f.x > 3.0  # through +pi, 0.28 rad, not back through 0 (6 rad)
    g = yaw_filter(0.0)
    g.update(2 * math.pi + 0.1, 0.0)
    assert g.x_dot > 0.0


def test_leash_keeps_the_reference_near_the_measured_yaw():
    f = yaw_filter(0.0)
    for i in range(2000):
        psi = wrap_pi(-5.0 * i * DT)  # the vehicle spins away
        x = f.update(0.0, psi)
        assert abs(wrap_pi(x - psi)) <= YAW_LEASH_RAD + 1e-12


def test_a_spinning_command_gives_a_rate_bounded_reference():
    f = yaw_filter(0.0)
    u = 0.0
    for _ in range(3000):
        u += 100.0 * DT  # an offboard yaw rate of 100 rad/s integrated
        f.update(u, f.x)
        assert abs(f.x_dot) <= YAW_RATE_MAX_RAD_S


def test_cascade_feeds_the_filtered_yaw_to_the_law():
    cfg = load_config(overrides={"controller": "nt_st_smc"})
    c = Cascade(cfg)
    st = VehicleState(0.0, (0.0, 0.0, -10.0), (0.0, 0.0, 0.0), quat_from_euler(0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    ref = Reference((0.0, 0.0, -10.0), yaw_rad=math.pi)
    c.step(st, Reference((0.0, 0.0, -10.0)))  # fresh: the filter starts on the command, 0
    prev = 0.0
    for _ in range(50):
        yaw_d = c.step(st, ref).status.eta_d_rad[2]
        assert 0.0 <= yaw_d - prev <= YAW_RATE_MAX_RAD_S * DT + 1e-12
        prev = yaw_d
    assert 0.0 < prev < 0.1  # turning, gently, not stepped to pi


@pytest.mark.parametrize("bad", (math.nan, math.inf, -math.inf))
def test_a_non_finite_command_or_yaw_holds_the_reference(bad):
    f = yaw_filter(0.2)
    f.update(1.0, 0.2)  # moving
    x = f.x
    assert math.isfinite(f.update(bad, 0.2))
    assert abs(f.x - x) < 0.01
    assert math.isfinite(f.update(1.0, bad))
    assert all(math.isfinite(v) for v in (f.x, f.x_dot, f.x_ddot))


def test_carry_over_keeps_the_turn_in_progress():
    cfg = load_config(overrides={"controller": "st_smc"})
    old = Cascade(cfg)
    old.yaw_ref.reset(0.4)
    old.yaw_ref.update(1.0, 0.4)
    new = Cascade(cfg)
    new.carry_over(old)
    assert (new.yaw_ref.x, new.yaw_ref.x_dot, new.yaw_ref.x_ddot) == (old.yaw_ref.x, old.yaw_ref.x_dot,
                                                                       old.yaw_ref.x_ddot)
    assert new.yaw_ref.x_dot > 0.0
