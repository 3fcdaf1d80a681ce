"""Tests of sim.plant.disturbances: schema, the S3 scenario disturbance, gusts and seeded turbulence."""

from __future__ import annotations

import itertools
import math
import statistics

import pytest

from fc.contracts.schema import ConfigError, from_dict
from fc.contracts.types import ZERO3
from sim.plant.disturbances import Disturbance, DisturbanceConfig

HALF_PI = math.pi / 2

# control.md 3, S3: a step for 10 <= t < 15 s, then sinusoids from t = 20 s (as a mission file would carry it)
S3 = {
    "steps": [{"start_s": 10, "end_s": 15, "force_ned_n": [1.0, -1.0, -1.5], "torque_frd_nm": [0.1, -0.1, -0.02]}],
    "sinusoids": [
        {
            "start_s": 20,
            "force_amplitude_ned_n": [0.5, 0.5, -0.5],
            "force_omega_rad_s": [0.8, 0.8, 1.2],
            "force_phase_rad": [0.0, -HALF_PI, 0.0],
            "torque_amplitude_frd_nm": [0.05, 0.05, -0.01],
            "torque_omega_rad_s": [2.0, 2.0, 3.0],
            "torque_phase_rad": [0.0, -HALF_PI, 0.0],
        }
    ],
}


def test_an_empty_config_is_no_disturbance():
    # Given `disturbance: {}` / When evaluated at any time / Then no force, torque or wind
    cfg = from_dict(DisturbanceConfig, {})
    assert cfg.is_none
    dist = Disturbance(cfg)
    for t in (0.0, 3.3, 100.0):
        assert dist.update(t) == (ZERO3, ZERO3, ZERO3)


def test_s3_disturbance_is_expressible_and_has_the_scenario_values():
    # Given the S3 disturbance written as a DisturbanceConfig
    dist = Disturbance(from_dict(DisturbanceConfig, S3, source="s3.yaml", prefix="disturbance"))
    # When evaluated before, during and after the step
    assert dist.update(9.999) == (ZERO3, ZERO3, ZERO3)
    for t in (10.0, 12.5, 14.999):
        f, tq, _ = dist.update(t)
        assert f == (1.0, -1.0, -1.5) and tq == (0.1, -0.1, -0.02)
    assert dist.update(15.0) == (ZERO3, ZERO3, ZERO3)
    assert dist.update(19.99) == (ZERO3, ZERO3, ZERO3)
    # Then from t = 20 s: force 0.5 (sin 0.8t, -cos 0.8t, -sin 1.2t), torque 0.05 (sin 2t, -cos 2t, -0.2 sin 3t)
    for t in (20.0, 21.7, 25.3, 60.0):
        f, tq, w = dist.update(t)
        s, c = math.sin, math.cos
        assert f == pytest.approx((0.5 * s(0.8 * t), -0.5 * c(0.8 * t), -0.5 * s(1.2 * t)), abs=1e-15)
        assert tq == pytest.approx((0.05 * s(2 * t), -0.05 * c(2 * t), -0.01 * s(3 * t)), abs=1e-15)
        assert w == ZERO3


def test_overlapping_steps_and_sinusoids_add():
    # Given two overlapping steps and a sinusoid ending at 3 s
    cfg = from_dict(DisturbanceConfig, {
        "steps": [{"start_s": 0, "end_s": 2, "force_ned_n": [1, 0, 0]}, {"start_s": 1, "torque_frd_nm": [0, 0, 2]}],
        "sinusoids": [{"end_s": 3, "force_amplitude_ned_n": [0, 0, 1], "force_omega_rad_s": [0, 0, 1]}],
    })
    dist = Disturbance(cfg)
    # When evaluated / Then contributions add while active (a step without end_s lasts forever)
    assert dist.update(1.5) == ((1.0, 0.0, math.sin(1.5)), (0.0, 0.0, 2.0), ZERO3)
    assert dist.update(100.0) == (ZERO3, (0.0, 0.0, 2.0), ZERO3)


def test_one_minus_cosine_gust_adds_to_the_mean_wind():
    # Given a 3 m/s mean North wind and a 2 s gust of (0, 4, -2) m/s starting at 5 s
    cfg = from_dict(DisturbanceConfig, {"wind": {
        "mean_ned_m_s": [3, 0, 0], "gusts": [{"start_s": 5, "duration_s": 2, "amplitude_ned_m_s": [0, 4, -2]}]}})
    dist = Disturbance(cfg)
    # When evaluated / Then mean outside the gust, half amplitude at a quarter, full at the middle
    assert dist.update(4.9)[2] == (3.0, 0.0, 0.0)
    assert dist.update(5.5)[2] == pytest.approx((3.0, 2.0, -1.0), abs=1e-12)
    assert dist.update(6.0)[2] == pytest.approx((3.0, 4.0, -2.0), abs=1e-12)
    assert dist.update(7.01)[2] == (3.0, 0.0, 0.0)


def _turbulence(seed: int, n: int, dt: float) -> list[tuple[float, float, float]]:
    cfg = from_dict(DisturbanceConfig, {"wind": {"turbulence_m_s": 1.5, "turbulence_tau_s": 0.5, "seed": seed}})
    dist = Disturbance(cfg)
    return [dist.update(i * dt)[2] for i in range(n)]


def test_turbulence_is_deterministic_for_a_seed():
    # Given two generators with the same seed and one with another / When sampled on the same times
    a, b, c = _turbulence(7, 200, 0.01), _turbulence(7, 200, 0.01), _turbulence(8, 200, 0.01)
    # Then the same seed repeats exactly and another seed differs
    assert a == b
    assert a != c


def test_turbulence_has_the_configured_std_and_time_constant():
    # Given turbulence std 1.5 m/s, tau 0.5 s, sampled every 0.05 s for 2000 s
    dt = 0.05
    samples = _turbulence(3, 40000, dt)
    north = [s[0] for s in samples]
    # When its statistics are estimated / Then std ~ 1.5 and lag-1 correlation ~ exp(-dt/tau)
    assert statistics.pstdev(north) == pytest.approx(1.5, rel=0.05)
    mean = statistics.fmean(north)
    num = sum((x - mean) * (y - mean) for x, y in itertools.pairwise(north))
    den = sum((x - mean) ** 2 for x in north)
    assert num / den == pytest.approx(math.exp(-dt / 0.5), abs=0.02)


def test_turbulence_holds_when_time_does_not_advance():
    # Given turbulence / When asked twice at the same time / Then the same wind
    cfg = from_dict(DisturbanceConfig, {"wind": {"turbulence_m_s": 1.0}})
    dist = Disturbance(cfg)
    dist.update(0.0)
    first = dist.update(0.3)
    assert dist.update(0.3) == first
    assert dist.turbulence_ned_m_s == first[2]
    assert dist.update(0.4) != first


@pytest.mark.parametrize(
    ("data", "key"),
    [
        ({"wind": {"turbulence_m_s": -1.0}}, "disturbance.wind.turbulence_m_s"),
        ({"wind": {"turbulence_tau_s": 0.0}}, "disturbance.wind.turbulence_tau_s"),
        ({"steps": [{"start_s": 5, "end_s": 5}]}, "end_s"),
        ({"steps": [{"force_ned_n": [1, float("nan"), 0]}]}, "disturbance.steps[0].force_ned_n[1]"),
        ({"sinusoids": [{"frce_amplitude_ned_n": [1, 0, 0]}]}, "disturbance.sinusoids[0].frce_amplitude_ned_n"),
        ({"wind": {"gusts": [{"duration_s": 0}]}}, "disturbance.wind.gusts[0].duration_s"),
        ({"wind": {"seed": 1.5}}, "disturbance.wind.seed"),
    ],
)
def test_a_bad_disturbance_fails_naming_the_key(data, key):
    # Given a bad value / When loaded / Then ConfigError names the dotted key
    with pytest.raises(ConfigError, match=key.replace("[", r"\[").replace("]", r"\]")):
        from_dict(DisturbanceConfig, data, source="m.yaml", prefix="disturbance")
