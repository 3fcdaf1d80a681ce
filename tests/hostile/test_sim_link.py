"""The fake-sim attack classes through the real sim link (fc.links.sim_link.SimClient, fc.links.loop.FcLoop).

A fake simulator on a real TCP socket (sim.app.fuzz.sim_target) flies the plant in lockstep and puts the
corpus's hostile HIL frames (NaN, inf, non-unit quaternions, int extremes, random payloads; stamped with the
current sim time) between good periods. The loop must answer every HIL_SENSOR (id 0) and never die; a hostile
state must be rejected (the fc's state stays the plant's truth); the vehicle's state must not change; and a
stale state while armed is a failsafe the ground station is told of.
"""

import random

import pytest

from fc.contracts.mav import mav
from sim.app.fuzz import corpus
from sim.app.fuzz.sim_target import SimTarget, hil_sensor_times

GROUND_PERIODS = 600  # the land detector confirms the ground (pre-arm) within this many periods
FRAMES_PER_FAULT = 200
HEARTBEAT_WAIT_S = 3.0  # wall clock: the fc heartbeats at 1 Hz of wall time
STATE_BOUNDS = pytest.mark.xfail(reason="needs wire-world (HIL state bounds, telemetry clamps): lat/lon/alt at "
                                        "the int32 extremes are taken as the vehicle's state (25,000 km away), and "
                                        "the next telemetry tick packs them out of range (struct.error): the fc "
                                        "loop dies", strict=True)
TIME_MAX = pytest.mark.xfail(reason="needs wire-world (telemetry clamps, HIL time bounds): one "
                                    "HIL_STATE_QUATERNION with time_usec 2^64-1 is taken, then GcsServer.tick packs "
                                    "time_boot_ms out of range (struct.error) and the fc loop dies", strict=True)
XFAIL: dict = {}


@pytest.fixture
def on_ground():
    t = SimTarget()
    try:
        assert t.periods(GROUND_PERIODS) == GROUND_PERIODS
        assert t.fc.prearm_ok()
        yield t
    finally:
        t.close()


def plant_state(t):
    """The corpus's HilState of the plant now (the good values a hostile frame starts from)."""
    x = t.sim.plant.raw_state
    truth = t.sim.sensors.truth((x[0], x[1], x[2]), (x[3], x[4], x[5]), (x[6], x[7], x[8], x[9]),
                                (x[10], x[11], x[12]), t.sim.plant.specific_force_frd())
    return corpus.HilState(q_wxyz=tuple(truth[0]), lat_e7=truth[4], lon_e7=truth[5], alt_mm=truth[6])


def hostile_periods(t, fault, n, seed):
    """n periods, each a good one and then one hostile frame of `fault` and a probe HIL_SENSOR (its answer
    shows the hostile frame was processed); the problems seen."""
    rng = random.Random(seed)
    problems = []
    for i in range(n):
        if t.sim.period() is None:
            return [*problems, f"period {i}: good HIL_SENSOR not answered"]
        t_us = t.sim.t_us - t.sim.period_us  # the period just answered: the plant is where that state said
        bad = corpus.hil_frame(rng, fault, i, t_us, plant_state(t))
        probe = t.sim.good_frames(t_us=t_us, with_state=False)
        expected = len(hil_sensor_times(bad)) + 1
        t.sim.send(bad + probe)
        got = t.sim.wait_answers(expected)
        if len(got) != expected:
            return [*problems, f"period {i}: {len(got)} of {expected} HIL_SENSOR answered"]
        err = t.state_error_m()
        st = t.est.state()
        if not err < 1e-3 or st is None or abs(st.t_s - t_us * 1e-6) > 1e-6:
            problems.append(f"period {i}: state off by {err} m, t {st.t_s if st else None}")
    return problems


@pytest.mark.parametrize("fault", [pytest.param(f, marks=XFAIL[f]) if f in XFAIL else f for f in corpus.HilFault],
                         ids=lambda f: f.name)
def test_hostile_hil_frames_are_answered_rejected_and_change_nothing(on_ground, fault):
    t = on_ground
    before = t.fingerprint()
    problems = hostile_periods(t, fault, FRAMES_PER_FAULT, seed=fault.value)
    assert t.crashes == 0 and t.alive, t.crash_log
    assert problems[:5] == []
    assert t.fingerprint() == before
    assert t.periods(10) == 10  # the loop goes on in lockstep


def test_the_vehicle_still_arms_after_hostile_hil_frames(on_ground):
    """A seeded mix of every fault class but the two that kill the loop today (their own tests above guard
    them: mixed in, whether the loop dies depends on when its wall-clock telemetry tick falls)."""
    t = on_ground
    rng = random.Random(7)
    for i in range(100):
        assert t.sim.period() is not None
        t_us = t.sim.t_us - t.sim.period_us
        bad = b"".join(f for fault, f in corpus.hostile_hil(rng, 5, t_us, plant_state(t)) if fault not in XFAIL)
        probe = t.sim.good_frames(t_us=t_us, with_state=False)
        expected = len(hil_sensor_times(bad)) + 1
        t.sim.send(bad + probe)
        assert len(t.sim.wait_answers(expected)) == expected, f"period {i}"
    assert t.periods(GROUND_PERIODS) == GROUND_PERIODS
    assert [a.result for a in t.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)] == [mav.MAV_RESULT_ACCEPTED]
    assert t.crashes == 0 and t.alive


def critical(m):
    """A HEARTBEAT of the fc in CRITICAL or EMERGENCY state."""
    return m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 1 and m.system_status in (
        mav.MAV_STATE_CRITICAL, mav.MAV_STATE_EMERGENCY)


def test_a_stale_state_in_the_air_is_a_reported_failsafe(on_ground):
    t = on_ground
    assert t.take_off()
    stale = round(2 * t.fc.cfg.nav.state_timeout_s / t.fc.cfg.control_dt_s)
    assert t.periods(stale, with_state=False) == stale  # still answered, every one
    assert t.crashes == 0 and t.alive
    assert t.fc.failsafe is not None
    told = [m for m in t.gcs.inbox if m.get_type() == "STATUSTEXT" and m.severity <= mav.MAV_SEVERITY_CRITICAL]
    assert told or t.gcs.wait(lambda m: m.get_type() == "STATUSTEXT" and m.severity <= mav.MAV_SEVERITY_CRITICAL,
                              HEARTBEAT_WAIT_S) is not None
    # the sim waits (lockstep: the vehicle's time stands still), the fc's 1 Hz wall-clock HEARTBEAT tells it
    assert t.gcs.wait(critical, HEARTBEAT_WAIT_S) is not None
