"""The fake-sim attack classes through the real sim link (fc.links.sim_link.SimClient, fc.links.loop.FcLoop).

A fake simulator on a real TCP socket (sim.app.fuzz.fakesim.FakeSim through sim.app.fuzz.sim_target) sends what
`python -m sim` sends (HIL_STATE_QUATERNION, HIL_GPS at the GPS rate and HIL_SENSOR from the seeded noisy sensor
models), flies the plant in lockstep and puts the corpus's hostile HIL frames (NaN, inf, non-unit quaternions,
int extremes, random payloads, bad GPS fixes: no fix, int extremes, time backwards, jumping or at its maximum, a
20 m glitch) between good periods. The fc flies on its default estimator, the onboard EKF (which reads HIL_SENSOR
and HIL_GPS), and on the truth (which reads HIL_STATE_QUATERNION): each variant gets the frames it reads. The
loop must answer every HIL_SENSOR (id 0) and never die; each bad frame is counted where the fc refuses it
(REFUSED_BY); the estimate stays within bounds of the plant's truth (the truth estimator: exactly the last good
state; the EKF: within EKF_POS_M and EKF_ATT_DEG); the vehicle's state must not change; and a stale state while
armed is a failsafe the ground station is told of. Hovering on the EKF, bad GPS fixes and frames off the clock
leave it in Hold where it was; a bad IMU sample every period (NaN, inf, 1e38: each counted and skipped by the
filter) is the IMU-failure failsafe, told to the ground station and flown down under control.

On the EKF the hostile frames are stamped half a period after the period just answered, so a HIL_SENSOR passes
the loop's sim clock and reaches the filter (on the truth they carry that period's own time, as the truth's
state checks are the ones under test there).
"""

import math
import random

import pytest

from fc.config.tree import load_config
from fc.contracts.estimator_status import Sensor
from fc.contracts.mav import mav
from fc.contracts.modes import Mode
from fc.estimation.estimator import Reject
from fc.flight.failsafe import FailsafeReason
from sim.app.fuzz import corpus
from sim.app.fuzz.sim_target import SimTarget, hil_sensor_times

F = corpus.HilFault
# on the ground until the pre-arm check passes: the truth at once (the land detector), the EKF after its alignment
# (EKF2_ALIGN_T 1 s still) and convergence (2 s on GPS), at 500 Hz
GROUND_PERIODS = {"truth": 600, "ekf": 2500}
FRAMES_PER_FAULT = 200
HEARTBEAT_WAIT_S = 3.0  # wall clock: the fc heartbeats at 1 Hz of wall time
EKF_POS_M = 0.5  # the EKF's estimate on the ground, hostile frames or not: this close to the truth
EKF_ATT_DEG = 1.5
STATE_FAULTS = [f for f in F if f.name.startswith("STATE_")]
GPS_FAULTS = [f for f in F if f.name.startswith("GPS_")]
SENSOR_FAULTS = [f for f in F if f not in STATE_FAULTS and f not in GPS_FAULTS]
# what each estimator reads (the EKF never reads HIL_STATE_QUATERNION, the truth never HIL_GPS)
READS = {"ekf": SENSOR_FAULTS + GPS_FAULTS, "truth": STATE_FAULTS + SENSOR_FAULTS}
SENSOR_TIME = (F.SENSOR_TIME_MAX, F.SENSOR_TIME_ZERO)
# where the fc refuses each bad frame, and how many of the n frames at least that counter shows (None: left to the
# parser or the sim clock in ways a random payload decides, or ignored by design: a GPS without a 3D fix, as PX4)
REFUSED_BY: dict[str, dict[F, tuple[str, float] | None]] = {
    "ekf": {
        F.SENSOR_NAN: ("ekf.bad_samples.accel", 1.0),  # out of bounds: counted and skipped by the filter
        F.SENSOR_INF: ("ekf.bad_samples.accel", 1.0),
        F.SENSOR_HUGE: ("ekf.bad_samples.accel", 1.0),
        F.SENSOR_TIME_MAX: ("loop.sensor_rejected", 2.0),  # off the sim clock (and the probe): no step, answered
        F.SENSOR_TIME_ZERO: ("loop.sensor_rejected", 2.0),
        F.RANDOM_PAYLOAD: None,
        F.GPS_NO_FIX: None,
        F.GPS_INT_EXTREMES: ("ekf.bad_samples.gps", 1.0),  # off the globe
        # the velocity gate at each GPS fusion (one a cycle), or the stale-data test once the same hostile fix has
        # come STALE_VALUE_COUNT times in a row between the true ones: refused either way
        F.GPS_SPEED_EXTREMES: ("ekf.refused.gps", 0.15),
        F.GPS_TIME_BACKWARDS: ("ekf.bad_samples.gps", 1.0),  # off the IMU's clock
        F.GPS_TIME_JUMP: ("ekf.bad_samples.gps", 1.0),
        F.GPS_TIME_MAX: ("ekf.bad_samples.gps", 1.0),
        F.GPS_GLITCH: ("ekf.refused.gps", 0.15),  # the position gate (or the stale-data test, as above)
        F.GPS_RANDOM_PAYLOAD: None,
    },
    "truth": {
        F.STATE_NAN: ("truth.rejected.non_finite", 1.0),
        F.STATE_INF: ("truth.rejected.non_finite", 1.0),
        F.STATE_QUAT_ZERO: ("truth.rejected.non_unit_quaternion", 1.0),
        F.STATE_QUAT_NOT_UNIT: ("truth.rejected.non_unit_quaternion", 1.0),
        F.STATE_INT_EXTREMES: ("truth.rejected.lat_lon", 1.0),
        F.STATE_TIME_MAX: ("truth.rejected.time_jump", 1.0),
        F.SENSOR_NAN: ("loop.sensor_rejected", 2.0),  # the period's own time again: refused by the sim clock
        F.SENSOR_INF: ("loop.sensor_rejected", 2.0),
        F.SENSOR_HUGE: ("loop.sensor_rejected", 2.0),
        F.SENSOR_TIME_MAX: ("loop.sensor_rejected", 2.0),
        F.SENSOR_TIME_ZERO: ("loop.sensor_rejected", 2.0),
        F.RANDOM_PAYLOAD: None,
    },
}
CASES = [pytest.param(est, f, id=f"{est}-{f.name}") for est in ("ekf", "truth") for f in READS[est]]


def make_target(estimator):
    t = SimTarget(load_config(overrides={"estimator": estimator}))
    try:
        assert t.periods(GROUND_PERIODS[estimator]) == GROUND_PERIODS[estimator]
        assert t.fc.prearm_ok()
    except BaseException:
        t.close()
        raise
    return t


@pytest.fixture
def on_ground(request):
    t = make_target(request.param)
    try:
        yield t
    finally:
        t.close()


def counters(t):
    """Every counter a refused HIL frame can land in, by name."""
    out = {"loop.sensor_rejected": t.loop.stats.sensor_rejected}
    out.update({f"parser.{k}": v for k, v in t.loop.sim.parser.drops.items()})
    if t.ekf is not None:
        out.update({f"ekf.bad_samples.{s.value}": n for s, n in t.ekf.bad_samples.items()})
        out.update({f"ekf.rejected.{s.value}": n for s, n in t.ekf.rejected.items()})
        out.update({f"ekf.stuck.{s.value}": n for s, n in t.ekf.stuck_samples.items()})
        out["ekf.refused.gps"] = t.ekf.rejected[Sensor.GPS] + t.ekf.stuck_samples[Sensor.GPS]
    else:
        out.update({f"truth.rejected.{r.value}": n for r, n in t.est.rejected.items()})
    return out


def hostile_periods(t, fault, n, seed):
    """n periods, each a good one and then one hostile frame of `fault` and a probe HIL_SENSOR (its answer
    shows the hostile frame was processed); the problems seen."""
    rng = random.Random(seed)
    problems = []
    ekf = t.ekf is not None
    for i in range(n):
        if t.sim.period() is None:
            return [*problems, f"period {i}: good HIL_SENSOR not answered"]
        t_us = t.sim.t_us - t.sim.period_us  # the period just answered: the plant is where that state said
        bad = corpus.hil_frame(rng, fault, i, t_us + (t.sim.period_us // 2 if ekf else 0), t.hil_state())
        expected = len(hil_sensor_times(bad)) + 1
        t.sim.send(bad + t.sim.probe())
        got = t.sim.wait_answers(expected)
        if got != expected:
            return [*problems, f"period {i}: {got} of {expected} HIL_SENSOR answered"]
        st = t.est.state()
        if st is None or abs(st.t_s - t_us * 1e-6) > 1e-6:
            problems.append(f"period {i}: state at t {st.t_s if st else None}, not {t_us * 1e-6}")
        elif ekf and not (t.state_error_m() < EKF_POS_M and t.attitude_error_deg() < EKF_ATT_DEG):
            problems.append(f"period {i}: estimate off by {t.state_error_m():.3f} m, {t.attitude_error_deg():.2f} deg")
        elif not ekf and not t.state_error_m() < 1e-3:
            problems.append(f"period {i}: state off by {t.state_error_m()} m")
    return problems


@pytest.mark.parametrize(("on_ground", "fault"), CASES, indirect=["on_ground"])
def test_hostile_hil_frames_are_answered_refused_and_change_nothing(on_ground, fault):
    t = on_ground
    est = "ekf" if t.ekf is not None else "truth"
    before, counted = t.fingerprint(), counters(t)
    problems = hostile_periods(t, fault, FRAMES_PER_FAULT, seed=fault.value)
    assert t.crashes == 0 and t.alive, t.crash_log
    assert problems[:5] == []
    assert t.fingerprint() == before
    after = counters(t)
    grew = {k: after[k] - counted[k] for k in after if after[k] != counted[k]}
    where = REFUSED_BY[est][fault]
    if where is not None:
        name, per_frame = where
        assert grew.get(name, 0) >= per_frame * FRAMES_PER_FAULT, grew
    if est == "ekf":
        assert t.ekf.restarts == 0 and t.ekf.valid  # the filter never restarted: its state stayed finite
        assert t.ekf.resets == dict.fromkeys(Sensor, 0), t.ekf.resets  # nor was it reset to a bad measurement
    else:
        assert set(grew) <= {"loop.sensor_rejected", *(f"truth.rejected.{r.value}" for r in Reject)}, grew
    assert t.periods(10) == 10  # the loop goes on in lockstep


@pytest.mark.parametrize("on_ground", ["ekf", "truth"], indirect=True)
def test_the_vehicle_still_arms_after_hostile_hil_frames(on_ground):
    """A seeded mix of every fault class the estimator reads, then good periods: arming is accepted."""
    t = on_ground
    est = "ekf" if t.ekf is not None else "truth"
    rng = random.Random(7)
    for i in range(100):
        assert t.sim.period() is not None
        t_us = t.sim.t_us - t.sim.period_us + (t.sim.period_us // 2 if est == "ekf" else 0)
        bad = b"".join(f for fault, f in corpus.hostile_hil(rng, 5, t_us, t.hil_state()) if fault in READS[est])
        expected = len(hil_sensor_times(bad)) + 1
        t.sim.send(bad + t.sim.probe())
        assert t.sim.wait_answers(expected) == expected, f"period {i}"
    assert t.periods(GROUND_PERIODS["truth"]) == GROUND_PERIODS["truth"]
    assert [a.result for a in t.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)] == [mav.MAV_RESULT_ACCEPTED]
    assert t.crashes == 0 and t.alive


def critical(m):
    """A HEARTBEAT of the fc in CRITICAL or EMERGENCY state."""
    return m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 1 and m.system_status in (
        mav.MAV_STATE_CRITICAL, mav.MAV_STATE_EMERGENCY)


@pytest.mark.parametrize("on_ground", ["truth"], indirect=True)  # the EKF never reads the state
def test_a_stale_state_in_the_air_is_a_reported_failsafe(on_ground):
    t = on_ground
    assert t.take_off()
    stale = round(2 * t.fc.cfg.nav.state_timeout_s / t.fc.cfg.control_dt_s)
    assert t.periods(stale, stale=True) == stale  # still answered, every one
    assert t.crashes == 0 and t.alive
    assert t.fc.failsafe is not None
    told = [m for m in t.gcs.inbox if m.get_type() == "STATUSTEXT" and m.severity <= mav.MAV_SEVERITY_CRITICAL]
    assert told or t.gcs.wait(lambda m: m.get_type() == "STATUSTEXT" and m.severity <= mav.MAV_SEVERITY_CRITICAL,
                              HEARTBEAT_WAIT_S) is not None
    # the sim waits (lockstep: the vehicle's time stands still), the fc's 1 Hz wall-clock HEARTBEAT tells it
    assert t.gcs.wait(critical, HEARTBEAT_WAIT_S) is not None


BAD_IMU = corpus.BAD_IMU
AIR_PERIODS = 150
HOLD_DRIFT_M = 0.5  # a hovering vehicle under hostile frames it refuses stays this close to where it was


@pytest.fixture
def hovering_on_ekf():
    t = make_target("ekf")
    try:
        assert t.take_off()
        assert t.periods(500) == 500  # settle in Hold
        yield t
    finally:
        t.close()


def air_periods(t, fault, n, seed):
    """n periods in the air, each followed by one hostile frame of `fault` (half a period later, so a HIL_SENSOR
    passes the sim clock) and the probe; how many were fully answered."""
    rng = random.Random(seed)
    for i in range(n):
        if t.sim.period() is None:
            return i
        t_us = t.sim.t_us - t.sim.period_us + t.sim.period_us // 2
        bad = corpus.hil_frame(rng, fault, i, t_us, t.hil_state())
        expected = len(hil_sensor_times(bad)) + 1
        t.sim.send(bad + t.sim.probe())
        if t.sim.wait_answers(expected) != expected:
            return i
    return n


def test_hovering_on_the_ekf_bad_gps_and_frames_off_the_clock_change_nothing(hovering_on_ekf):
    """In Hold on the EKF, every fault class but a bad IMU sample in turn: refused and counted as on the ground,
    the vehicle stays in Hold where it was, the estimate near the truth."""
    t = hovering_on_ekf
    before = t.fingerprint()
    x0 = t.sim.world.plant.raw_state[:3]
    for fault in (f for f in READS["ekf"] if f not in BAD_IMU):
        counted = counters(t)
        assert air_periods(t, fault, AIR_PERIODS, fault.value) == AIR_PERIODS, fault
        after = counters(t)
        where = REFUSED_BY["ekf"][fault]
        if where is not None:
            assert after[where[0]] - counted[where[0]] >= where[1] * AIR_PERIODS, (fault, after, counted)
        assert t.fingerprint() == before, fault
        assert math.dist(t.sim.world.plant.raw_state[:3], x0) < HOLD_DRIFT_M, fault
        assert t.state_error_m() < EKF_POS_M and t.attitude_error_deg() < EKF_ATT_DEG, fault
    assert t.ekf.restarts == 0 and t.ekf.resets == dict.fromkeys(Sensor, 0)
    assert t.crashes == 0 and t.alive


@pytest.mark.parametrize("fault", BAD_IMU, ids=lambda f: f.name)
def test_a_bad_imu_frame_forged_with_the_sims_own_time_does_not_displace_its_frame(hovering_on_ekf, fault):
    """A bad IMU frame sent just before each of the sim's frames, with the same time: the sim's frame is still
    taken and flown on (the clock lets a frame of the time of one the filter dropped in once), so the filter
    integrates every true sample and the estimate stays on the truth, while the bad samples are counted."""
    t = hovering_on_ekf
    rng = random.Random(fault.value)
    rejected = t.loop.stats.sensor_rejected
    n = 100
    bad = t.ekf.bad_samples[Sensor.ACCEL]
    for i in range(n):
        t.sim.inject(lambda t_us, st, i=i: corpus.hil_frame(rng, fault, i, t_us, st))
        assert t.sim.period() is not None
    assert t.sim.period() is not None  # a clean period: its answer comes after every frame before it was flown
    assert t.ekf.t_us == t.sim.t_us - t.sim.period_us
    assert t.ekf.bad_samples[Sensor.ACCEL] - bad == n
    assert t.loop.stats.sensor_rejected == rejected
    assert t.state_error_m() < EKF_POS_M and t.attitude_error_deg() < EKF_ATT_DEG
    assert t.crashes == 0 and t.alive


@pytest.mark.parametrize("fault", BAD_IMU, ids=lambda f: f.name)
def test_hovering_on_the_ekf_a_failing_imu_is_a_reported_failsafe(hovering_on_ekf, fault):
    """A bad IMU sample (NaN, inf, 1e38) every period in the air: each counted and skipped by the filter, and the
    failing sensor a failsafe the ground station is told of, flown under control (no motor cut, no crash)."""
    t = hovering_on_ekf
    assert air_periods(t, fault, AIR_PERIODS, fault.value) == AIR_PERIODS
    assert t.ekf.bad_samples[Sensor.ACCEL] >= AIR_PERIODS
    assert t.crashes == 0 and t.alive
    assert t.fc.failsafe is FailsafeReason.IMU_FAILURE and t.fc.mode is Mode.LAND
    assert any(FailsafeReason.IMU_FAILURE.value in text for text in t.statustexts())
    assert t.sim.world.plant.raw_state[2] < -1.0  # still in the air a moment later: a landing, no motor cut
