"""Inverse mixer: hover (T1), inverse of the forward map, and the saturation priority (T14)."""

import math
import random

import pytest

from fc.config.tree import load_config
from fc.control.mixer import Mixer

MODEL = load_config().model
MG = MODEL.mass_kg * 9.81


def forward(o, m=MODEL):
    s = [x * x for x in o]
    ct, cd, l = m.c_thrust_n_s2, m.c_drag_nm_s2, m.arm_m
    return (ct * sum(s), l * ct * (s[3] - s[1]), l * ct * (s[0] - s[2]), cd * (s[0] - s[1] + s[2] - s[3]))


def test_hover_gives_four_equal_speeds():
    # T1
    out = Mixer(MODEL).mix(MG, 0.0, 0.0, 0.0)
    assert out.omega_rad_s == pytest.approx((503.08,) * 4, abs=0.01)
    assert out.u == pytest.approx((1 / math.sqrt(2),) * 4)
    assert not out.saturated


def test_inverse_is_the_inverse_of_the_forward_mixer():
    rng = random.Random(1)
    mixer = Mixer(MODEL)
    for _ in range(200):
        w = (rng.uniform(0.6, 1.4) * MG, rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.1, 0.1))
        out = mixer.mix(*w)
        if not out.saturated:
            assert forward(out.omega_rad_s) == pytest.approx(w, rel=1e-9, abs=1e-9)


def test_yaw_is_shrunk_first():
    # T14: (m g, 0.5, 0.5, 1.0) keeps U1..U3, U4 -> 0.655
    out = Mixer(MODEL).mix(MG, 0.5, 0.5, 1.0)
    assert out.saturated
    assert out.wrench[:3] == pytest.approx((MG, 0.5, 0.5))
    assert out.wrench[3] == pytest.approx(0.655, abs=1e-3)
    assert forward(out.omega_rad_s) == pytest.approx(out.wrench, abs=1e-6)


def test_roll_pitch_scaled_when_yaw_cannot_help():
    # T14: (m g, 5, 0, 0.1) drops U4 and scales U2 to 3.644 N m with U1 kept
    out = Mixer(MODEL).mix(MG, 5.0, 0.0, 0.1)
    assert out.wrench == pytest.approx((MG, 3.644, 0.0, 0.0), abs=1e-3)
    assert forward(out.omega_rad_s) == pytest.approx(out.wrench, abs=1e-4)


@pytest.mark.parametrize("u1", [-10.0, 1e6])
def test_thrust_clipped_to_what_rotors_give(u1):
    out = Mixer(MODEL).mix(u1, 0.0, 0.0, 0.0)
    assert out.saturated
    assert all(0.0 <= u <= 1.0 for u in out.u)


def test_random_wrenches_stay_in_bounds_and_finite():
    rng = random.Random(7)
    mixer = Mixer(MODEL)
    for _ in range(2000):
        out = mixer.mix(rng.uniform(-50, 150), rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-5, 5))
        assert all(math.isfinite(u) and 0.0 <= u <= 1.0 + 1e-12 for u in out.u)
