"""LandDetector: touchdown after a calm period, reset by motion or thrust; takeoff only with the rotors driven."""

import pytest

from fc.contracts.types import VehicleState
from fc.flight.land_detector import LandDetector, LandEvent

HOVER_N = 20.0
DT = 0.002
HOME = (0.0, 0.0, 0.0)


def state(t_s, z_m=0.0, v_d_m_s=0.0):
    return VehicleState(t_s, (0.0, 0.0, z_m), (0.0, 0.0, v_d_m_s), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def run(det, seconds, u1_n=0.0, v_d_m_s=0.0, t0=0.0, home=None, z_m=0.0):
    events = []
    for k in range(round(seconds / DT)):
        ev = det.update(state(t0 + k * DT, z_m, v_d_m_s), u1_n, DT, home)
        if ev is not None:
            events.append((t0 + k * DT, ev))
    return events


def test_not_landed_at_boot():
    assert not LandDetector(HOVER_N, 1.0).landed


def test_touchdown_after_the_detection_time_at_rest():
    det = LandDetector(HOVER_N, 1.0)
    events = run(det, 2.0)
    assert [e for _, e in events] == [LandEvent.TOUCHDOWN]
    assert events[0][0] == pytest.approx(1.0 - DT, abs=1.5 * DT) and det.landed
    assert det.landed_since_s == events[0][0]


def test_motion_restarts_the_detection_time():
    det = LandDetector(HOVER_N, 1.0)
    run(det, 0.8)
    assert run(det, 0.01, v_d_m_s=0.5) == []  # moving at 0.5 m/s
    assert run(det, 0.8) == [] and not det.landed
    assert run(det, 0.3) != []


def test_thrust_near_hover_is_not_resting():
    det = LandDetector(HOVER_N, 0.5)
    assert run(det, 2.0, u1_n=0.8 * HOVER_N) == [] and not det.landed
    assert run(det, 1.0, u1_n=0.79 * HOVER_N) != []


def test_takeoff_only_with_the_rotors_driven_above_home():
    det = LandDetector(HOVER_N, 0.5)
    run(det, 1.0)
    assert det.landed
    assert run(det, 0.1, z_m=-2.0) == []  # idle rotors (no home given): still landed
    assert run(det, 0.1, home=HOME, z_m=-0.4) == []  # driven, but less than 0.5 m up
    ev = det.update(state(1.3, -0.6, -1.0), HOVER_N, DT, HOME)
    assert ev is LandEvent.TAKEOFF and not det.landed and det.landed_since_s is None
