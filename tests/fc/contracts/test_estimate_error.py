"""The result JSON's `estimate_error` (fc.contracts.estimate_error): RMS and maxima of position, velocity and
attitude error against the truth, zeros without samples."""

import math

import pytest

from fc.contracts.estimate_error import EstimateError, attitude_error_vec

KEYS = {"pos_rms_m", "pos_max_m", "vel_rms_m_s", "vel_max_m_s", "att_rms_deg", "att_max_deg"}
LEVEL = (1.0, 0.0, 0.0, 0.0)


def yaw(deg: float) -> tuple[float, float, float, float]:
    h = math.radians(deg) / 2.0
    return (math.cos(h), 0.0, 0.0, math.sin(h))


def test_no_samples_is_all_zeros():
    r = EstimateError().result()
    assert set(r) == KEYS and all(v == 0.0 for v in r.values())


def test_rms_and_max_of_known_errors():
    e = EstimateError()
    e.add((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), LEVEL, (3.0, 4.0, 0.0), (0.0, 0.0, 1.0), yaw(2.0))  # 5 m, 1 m/s, 2 deg
    e.add((1.0, 1.0, 1.0), (1.0, 0.0, 0.0), yaw(10.0), (1.0, 1.0, 1.0), (1.0, 0.0, 0.0), yaw(10.0))  # exact
    r = e.result()
    assert e.samples == 2
    assert r["pos_rms_m"] == pytest.approx(5.0 / math.sqrt(2.0)) and r["pos_max_m"] == pytest.approx(5.0)
    assert r["vel_rms_m_s"] == pytest.approx(1.0 / math.sqrt(2.0)) and r["vel_max_m_s"] == pytest.approx(1.0)
    assert r["att_rms_deg"] == pytest.approx(2.0 / math.sqrt(2.0)) and r["att_max_deg"] == pytest.approx(2.0)


def test_the_attitude_error_is_the_rotation_from_the_estimate_to_the_truth_either_quaternion_sign():
    v = attitude_error_vec(yaw(30.0), yaw(10.0))
    assert v == pytest.approx((0.0, 0.0, math.radians(20.0)))
    w, x, y, z = yaw(10.0)
    assert attitude_error_vec(yaw(30.0), (-w, -x, -y, -z)) == pytest.approx(v)
