"""Unit tests of the one sliding-mode axis law (control.md 2.1, T15)."""

import math

import pytest

from fc.contracts.geometry import sig, wrap_pi
from fc.control.smc import SmcAxis, SmcGains, Surface

DT = 0.002


def gains(surface: Surface, **kw) -> SmcGains:
    base = {"lam": 2.0, "k1": 5.0, "k2": 5.0, "delta": 0.1, "w_max": 1.0}
    base.update(kw)
    return SmcGains(surface=surface, **base)


def test_sig_is_defined_for_negative_numbers():
    # T15: sig(-8, 1/3) = -2, no NaN, no complex
    assert sig(-8.0, 1.0 / 3.0) == pytest.approx(-2.0)
    assert sig(0.0, 4.0 / 3.0) == 0.0
    assert sig(2.0, 0.5) == pytest.approx(math.sqrt(2.0))


@pytest.mark.parametrize("surface", list(Surface))
def test_zero_error_gives_feedforward(surface):
    # Given zero error and zero integral, when stepped, then a_cmd is the reference acceleration
    ax = SmcAxis(gains(surface), DT)
    assert ax.update(0.0, 0.0, 1.25) == pytest.approx(1.25)
    assert ax.s == 0.0


@pytest.mark.parametrize("surface", list(Surface))
def test_positive_error_commands_negative_acceleration(surface):
    ax = SmcAxis(gains(surface), DT)
    assert ax.update(0.5, 0.0) < 0.0
    ax = SmcAxis(gains(surface), DT)
    assert ax.update(0.0, 0.5) < 0.0
    ax = SmcAxis(gains(surface), DT)
    assert ax.update(-0.5, -0.1) > 0.0


def test_st_surface_is_edot_plus_lambda_e():
    ax = SmcAxis(gains(Surface.ST, lam=3.0), DT)
    ax.update(0.2, -0.1)
    assert ax.s == pytest.approx(-0.1 + 3.0 * 0.2)


def test_nt_surface_is_e_plus_sig_edot_gamma_over_lambda():
    ax = SmcAxis(gains(Surface.NT, lam=3.0), DT)
    ax.update(0.2, -0.1)
    assert ax.s == pytest.approx(0.2 - (0.1 ** (4.0 / 3.0)) / 3.0)


@pytest.mark.parametrize("e_dot", [0.0, 1e-300, -1e-300, 5e-324, -5e-324, 1e-12, -1e-12])
@pytest.mark.parametrize("eps", [0.0, 0.5])
def test_nt_law_is_finite_at_and_near_zero_edot(e_dot, eps):
    # T15 / D2: no |e_dot|^(gamma-1) in a denominator; at e_dot = 0 the law returns a finite value
    ax = SmcAxis(gains(Surface.NT, eps=eps), DT)
    for e in (0.0, 1e-9, -3.0):
        a = ax.update(e, e_dot)
        assert math.isfinite(a) and math.isfinite(ax.s) and math.isfinite(ax.w)


def test_nt_at_zero_edot_returns_v():
    # T15: the NT law at e_dot = 0 returns a_cmd = v (no damping term)
    ax = SmcAxis(gains(Surface.NT, k1=2.0), DT)
    a = ax.update(0.25, 0.0)
    assert a == pytest.approx(-2.0 * math.sqrt(0.25))


def test_integral_is_clamped_anti_windup():
    ax = SmcAxis(gains(Surface.ST, k2=100.0, w_max=0.7), DT)
    for _ in range(5000):
        ax.update(3.0, 0.0)
    assert ax.w == pytest.approx(-0.7)


def test_integral_may_only_shrink_while_saturated():
    ax = SmcAxis(gains(Surface.ST), DT)
    ax.update(1.0, 0.0, limit=True)
    assert ax.w == 0.0  # would grow: held
    ax.reset(-0.5)
    ax.update(-1.0, 0.0, limit=True)
    assert abs(ax.w) < 0.5  # shrinks: allowed


def test_linear_patch_below_s_lin_is_continuous():
    # D4: k1 s_lin^(-1/2) s below s_lin equals k1 sqrt(s) at s = s_lin
    g = gains(Surface.ST, lam=1.0, k1=1.0, k2=0.0, s_lin=0.04)
    inside, outside = SmcAxis(g, DT), SmcAxis(g, DT)
    a_in = inside.update(0.04 - 1e-12, 0.0)
    a_out = outside.update(0.04 + 1e-12, 0.0)
    assert a_in == pytest.approx(a_out, abs=1e-6)
    lin = SmcAxis(g, DT)
    assert lin.update(0.01, 0.0) == pytest.approx(-(0.04 ** -0.5) * 0.01)


def test_one_step_cap_never_overshoots_the_surface():
    # D6: with a huge k1 the reaching term is capped at |s| / dt (ST, b_s = 1)
    ax = SmcAxis(gains(Surface.ST, lam=1.0, k1=1e6, k2=0.0), DT)
    a = ax.update(0.001, 0.0)
    assert a == pytest.approx(-0.001 / DT)


def test_yaw_error_is_wrapped():
    ax = SmcAxis(gains(Surface.ST), DT, error_map=wrap_pi)
    ax.update(2 * math.pi - 0.1, 0.0)
    assert ax.e == pytest.approx(-0.1)


@pytest.mark.parametrize("a", [0.0, math.pi, -math.pi, 3 * math.pi, 7.0, -7.0, 1e-17])
def test_wrap_pi_range(a):
    w = wrap_pi(a)
    assert -math.pi < w <= math.pi
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-12)


@pytest.mark.parametrize("surface", list(Surface))
def test_closed_loop_double_integrator_converges(surface):
    # Given x_ddot = u + d with a constant d, when the STA runs, then e -> 0 (the integral absorbs d)
    ax = SmcAxis(gains(surface, lam=2.0, k1=3.0, k2=3.0, w_max=2.0), DT)
    x, v, d = 1.0, 0.0, 0.4
    for _ in range(int(20 / DT)):
        a = ax.update(x, v)
        v += (a + d) * DT
        x += v * DT
    assert abs(x) < 2e-3
    assert ax.w == pytest.approx(-d, abs=0.05)
