"""Position loop directions, the thrust-vector inversion and its limits (T12, control.md 2.4)."""

import math
import random

import pytest

from fc.config.tree import load_config
from fc.contracts.geometry import quat_from_euler, rotate
from fc.contracts.types import Reference
from fc.control.position import PositionController

CFG = load_config(overrides={"controller": "st_smc"})
HOLD = Reference((0.0, 0.0, -10.0))


def step(p, v=(0.0, 0.0, 0.0), psi=0.0, ref=HOLD, cfg=CFG):
    return PositionController(cfg).update(p, v, ref, psi, 1.0)


def test_north_command_pitches_nose_down():
    # T12: the vehicle is South of the reference -> a_cmd North -> theta_d < 0
    phi_d, theta_d, _, _ = step((-1.0, 0.0, -10.0))
    assert theta_d < 0.0 and abs(phi_d) < 1e-12


def test_east_command_rolls_right():
    phi_d, theta_d, _, _ = step((0.0, -1.0, -10.0))
    assert phi_d > 0.0 and abs(theta_d) < 1e-12


def test_below_reference_gives_more_thrust():
    # T12: 0.5 m below (e_D > 0) -> a_D < 0 -> U1 > m g
    _, _, u1, _ = step((0.0, 0.0, -9.5))
    assert u1 > CFG.model.mass_kg * 9.81


def test_atan2_form_equals_paper_asin_form():
    rng = random.Random(3)
    for _ in range(200):
        psi = rng.uniform(-math.pi, math.pi)
        p = (rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), -10 + rng.uniform(-0.3, 0.3))
        phi_d, theta_d, _, thrust = step(p, psi=psi)
        f = thrust
        n = math.sqrt(sum(x * x for x in f))
        ux, uy = f[0] / n, f[1] / n  # the paper's Ux, Uy are b3_N, b3_E with b3 = R e3 = f / |f|
        phi_p = math.asin(ux * math.sin(psi) - uy * math.cos(psi))
        theta_p = math.asin((ux * math.cos(psi) + uy * math.sin(psi)) / math.cos(phi_p))
        assert phi_d == pytest.approx(phi_p, abs=1e-9)
        assert theta_d == pytest.approx(theta_p, abs=1e-9)
        # and R(phi_d, theta_d, psi) e3 == f / |f|
        b3 = rotate(quat_from_euler(phi_d, theta_d, psi), (0.0, 0.0, 1.0))
        assert b3 == pytest.approx(tuple(x / n for x in f), abs=1e-9)


def test_tilt_limit_keeps_vertical_priority():
    # Given a huge horizontal error, the commanded tilt stays at 35 deg
    cfg = load_config(overrides={"inner_loop": "ideal"})
    _phi_d, theta_d, _, f = step((-1000.0, 0.0, -10.0), cfg=cfg)
    assert math.degrees(abs(theta_d)) == pytest.approx(35.0, abs=1e-6)
    assert f[2] > 0


def test_vertical_thrust_never_below_floor():
    # Far above the reference: the z law would command free fall; f_D >= 0.3 g
    _, _, u1, f = step((0.0, 0.0, -1000.0))
    assert u1 >= 0.3 * 9.81 * CFG.model.mass_kg - 1e-9
    assert f[2] >= 0.3 * 9.81 - 1e-9


def test_attitude_only_reference_passes_angles_through():
    ref = Reference((0.0, 0.0, -10.0), roll_pitch_rad=(0.1, -0.2))
    phi_d, theta_d, _, _ = step((5.0, 5.0, -10.0), ref=ref)
    assert (phi_d, theta_d) == (0.1, -0.2)
