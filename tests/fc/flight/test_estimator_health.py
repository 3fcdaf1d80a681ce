"""The estimator's status in the fc: PX4's position checks, the pre-arm verdict and the estimator failsafes, on
synthetic EstimatorStatus sequences (pure: the FlightController over the in-process plant, no sockets)."""

import math

import pytest

from fc.config.params import ParamError, ParamStore
from fc.config.tree import load_config
from fc.contracts.estimator_status import (
    NO_STATUS,
    TRUTH_FLAGS,
    EstimatorKind,
    EstimatorStatus,
    Sensor,
    SensorFault,
    truth_status,
)
from fc.contracts.mav import mav
from fc.contracts.modes import CommandResult, Mode
from fc.flight.commands import Arm, Land, SetMode, Takeoff
from fc.flight.controller import FlightController
from fc.flight.estimator_health import EstimatorHealth, PositionCheck, Prearm
from fc.flight.events import SEV_CRITICAL, SEV_INFO, SEV_WARNING
from fc.flight.failsafe import FailsafeReason
from sim.app.bench import hovering_fc
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant

GPS_LOST = ((Sensor.GPS, SensorFault.TIMEOUT),)


def ekf(t, flags=TRUTH_FLAGS, eph=0.5, unhealthy=()):
    return EstimatorStatus(t, EstimatorKind.EKF, flags, pos_horiz_accuracy_m=eph, pos_vert_accuracy_m=0.8,
                           unhealthy=unhealthy)


class Ground:
    """A FlightController resting on the ground over the in-process plant."""

    def __init__(self):
        cfg = load_config()
        self.fc = FlightController(cfg)
        self.sim = InProcessSim(Plant(load_profile("paper")), control_hz=cfg.control_rate_hz)

    def run(self, seconds, status=None):
        """`seconds` of steps, told `status(t)` every 10 ms."""
        fc, sim = self.fc, self.sim
        for k in range(round(seconds * 500)):
            if status is not None and k % 5 == 0:
                fc.on_estimator_status(status(sim.t_s))
            sim.advance(fc.step(sim.state()))
        return fc


def landed_fc(status=None):
    """A FlightController the land detector saw resting on the ground, told `status` every 10 ms."""
    fc = Ground().run(2.0, status)
    assert fc.landed
    return fc


def drain(fc):
    out = list(fc.events)
    fc.events.clear()
    return out


# ---------------------------------------------------------------------- PX4's position check, pure
def test_a_position_valid_from_the_first_status_needs_no_probation():
    check = PositionCheck()
    assert check.update(0.0, True, 1.0, 5.0)


def test_a_failed_position_is_valid_again_only_after_a_second_of_good_statuses():
    check = PositionCheck()
    assert not check.update(0.0, False, 1.0, 5.0)
    assert not check.update(0.5, True, 1.0, 5.0)
    assert not check.update(1.0, True, 1.0, 5.0)  # PX4: strictly more than 1 s after the last failure
    assert check.update(1.01, True, 1.0, 5.0)


def test_a_valid_position_is_lost_at_two_and_a_half_times_the_threshold_not_at_it():
    check = PositionCheck()
    assert check.update(0.0, True, 4.0, 5.0)
    assert check.update(1.0, True, 12.4, 5.0)  # hysteresis in level
    assert not check.update(2.0, True, 12.5, 5.0)
    assert not check.update(3.0, True, 4.9, 5.0)  # probation again
    assert not check.update(2.0 + 1.0, True, 4.9, 5.0)
    assert check.update(3.1, True, 4.9, 5.0)


def test_an_invalid_position_is_not_made_valid_by_an_accuracy_below_the_threshold():
    check = PositionCheck()
    assert not check.update(0.0, True, 5.0, 5.0)  # strictly below
    assert not check.update(5.0, True, math.nan, 5.0)
    assert not check.update(10.0, False, 0.1, 5.0)  # the estimator's own flags first


def test_a_negative_threshold_checks_the_flags_alone():
    health = EstimatorHealth(-1.0)
    health.update(ekf(0.0, eph=1000.0), armed=False)
    assert health.local_position_valid and health.prearm() is None


def test_without_any_status_the_state_is_taken_as_the_truth():
    health = EstimatorHealth(5.0)
    assert health.status is None and health.prearm() is None and health.local_position_valid
    assert health.unhealthy_bits() == 0 and health.critical_fault() is None


def test_unhealthy_sensors_map_to_their_sys_status_bits():
    health = EstimatorHealth(5.0)
    health.update(ekf(0.0, unhealthy=((Sensor.MAG, SensorFault.REJECTED), (Sensor.GPS, SensorFault.TIMEOUT))),
                  armed=False)
    assert health.unhealthy_bits() == mav.MAV_SYS_STATUS_SENSOR_3D_MAG | mav.MAV_SYS_STATUS_SENSOR_GPS
    assert health.critical_fault() is None


# ---------------------------------------------------------------------- the pre-arm check
@pytest.mark.parametrize(("status", "why", "text"), [
    (lambda t: NO_STATUS, Prearm.NO_ESTIMATE, "Preflight Fail: ekf2 missing data"),
    (lambda t: ekf(t, flags=TRUTH_FLAGS & ~mav.ESTIMATOR_ATTITUDE), Prearm.ATTITUDE,
     "Preflight Fail: attitude estimate invalid"),
    (lambda t: ekf(t, unhealthy=((Sensor.BARO, SensorFault.STUCK),)), Prearm.SENSOR, "Preflight Fail: Baro stuck"),
    # a stuck compass or GPS refuses too (a disturbed compass only warns; a GPS timeout counts through the position)
    (lambda t: ekf(t, unhealthy=((Sensor.MAG, SensorFault.STUCK),)), Prearm.SENSOR, "Preflight Fail: Compass stuck"),
    (lambda t: ekf(t, unhealthy=((Sensor.GPS, SensorFault.STUCK),)), Prearm.SENSOR, "Preflight Fail: GPS stuck"),
    (lambda t: ekf(t, eph=6.0), Prearm.LOCAL_POSITION, "Preflight Fail: local position estimate invalid"),
    (lambda t: ekf(t, flags=TRUTH_FLAGS & ~mav.ESTIMATOR_POS_HORIZ_REL), Prearm.LOCAL_POSITION,
     "Preflight Fail: local position estimate invalid"),
])
def test_arming_is_temporarily_rejected_with_px4s_reason_until_the_estimate_is_valid(status, why, text):
    fc = landed_fc(status)
    drain(fc)
    assert not fc.prearm_ok() and fc.health.prearm() is why
    assert fc.command(Arm()) is CommandResult.TEMPORARILY_REJECTED and not fc.armed
    assert drain(fc) == [(SEV_CRITICAL, text)]


def test_a_disturbed_compass_does_not_refuse_arming():
    fc = landed_fc(lambda t: ekf(t, unhealthy=((Sensor.MAG, SensorFault.REJECTED),)))
    drain(fc)
    assert fc.health.prearm() is None


def test_arming_is_accepted_once_the_estimate_has_been_good_for_the_probation():
    # Given an estimator aligning: no position for 2 s, then a good one
    def aligning(t):
        return ekf(t, flags=TRUTH_FLAGS if t >= 2.0 else mav.ESTIMATOR_ATTITUDE)

    ground = Ground()
    fc = ground.run(2.9, aligning)
    assert fc.landed and fc.health.prearm() is Prearm.LOCAL_POSITION  # 0.9 s of good statuses
    ground.run(0.2, aligning)
    assert fc.health.prearm() is None and fc.prearm_ok()
    assert fc.command(Arm()) is CommandResult.ACCEPTED and fc.armed


def test_a_disturbed_compass_on_the_ground_warns_and_does_not_refuse_arming():
    fc = landed_fc(lambda t: ekf(t, unhealthy=((Sensor.MAG, SensorFault.REJECTED),)))
    assert drain(fc) == [(SEV_WARNING, "Compass: rejected by the estimator")]
    assert fc.command(Arm()) is CommandResult.ACCEPTED


def test_an_estimator_clock_restart_starts_the_probation_afresh():
    check = PositionCheck()
    assert not check.update(100.0, False, 1.0, 5.0)
    assert not check.update(0.0, True, 1.0, 5.0)  # a new simulator: its clock starts again
    assert check.update(1.01, True, 1.0, 5.0)


def test_arming_is_accepted_on_the_truths_status():
    fc = landed_fc(truth_status)
    assert drain(fc) == []  # a healthy estimate says nothing
    assert fc.command(Arm()) is CommandResult.ACCEPTED


# ---------------------------------------------------------------------- estimator failsafes in the air
def hover_then(statuses):
    """A vehicle in Hold at 10 m told each (t offset [s], status maker) of `statuses`, stepping 10 ms between."""
    fc, sim = hovering_fc()
    drain(fc)
    t0 = sim.t_s
    for dt, make in statuses:
        while sim.t_s < t0 + dt:
            sim.advance(fc.step(sim.state()))
        fc.on_estimator_status(make(sim.t_s))
    return fc, sim


def gps_loss(eph_rate_m_s=1.0, until_s=14.0):
    """GPS lost at t0: the estimator dead-reckons, its accuracy growing `eph_rate_m_s` from 0.5 m."""
    return [(k * 0.1, lambda t, e=0.5 + eph_rate_m_s * k * 0.1: ekf(t, eph=e, unhealthy=GPS_LOST))
            for k in range(round(until_s * 10))]


def test_gps_loss_dead_reckons_then_descends_once_the_position_grows_uncertain():
    # When the GPS is lost in Hold and the estimate's accuracy grows 1 m/s
    fc, _ = hover_then(gps_loss(until_s=10.0))
    # Then at 10.5 m it still holds (dead reckoning), having warned once
    assert fc.mode is Mode.HOLD and fc.failsafe is None and not fc.fly_blind
    assert drain(fc) == [(SEV_WARNING, "GPS: timeout"), (SEV_WARNING, "GNSS data fusion stopped")]
    # and past 0.9 x 2.5 x COM_POS_FS_EPH it warns, past 2.5 x it descends blind (PX4's Descend, shown as Land)
    for k in range(100, 140):
        fc.on_estimator_status(ekf(100.0 + k * 0.1, eph=0.5 + k * 0.1, unhealthy=GPS_LOST))
    events = drain(fc)
    assert events == [(SEV_CRITICAL, "Estimated position error is approaching the failsafe threshold"),
                      (SEV_INFO, "Mode AUTO.LAND"), (SEV_CRITICAL, "Position estimate lost: descending")]
    assert fc.mode is Mode.LAND and fc.failsafe is FailsafeReason.POSITION_LOST and fc.fly_blind


def test_the_position_lost_failsafe_acts_once_and_ends_when_the_position_is_valid_again():
    fc, _ = hover_then([(0.0, lambda t: ekf(t, eph=20.0, unhealthy=GPS_LOST))])
    assert fc.fly_blind and fc.failsafe is FailsafeReason.POSITION_LOST
    drain(fc)
    fc.on_estimator_status(ekf(1000.0, eph=30.0, unhealthy=GPS_LOST))
    assert drain(fc) == []  # told once
    fc.on_estimator_status(ekf(1001.0, eph=1.0))
    assert fc.fly_blind  # the probation
    assert drain(fc) == [(SEV_INFO, "GPS: healthy again"), (SEV_INFO, "GNSS data fusion started")]
    fc.on_estimator_status(ekf(1002.1, eph=1.0))
    assert not fc.fly_blind


def test_while_descending_blind_a_mode_needing_a_position_is_refused_and_land_accepted():
    fc, _ = hover_then([(0.0, lambda t: ekf(t, eph=20.0, unhealthy=GPS_LOST))])
    drain(fc)
    assert fc.command(SetMode(Mode.HOLD)) is CommandResult.TEMPORARILY_REJECTED
    assert fc.mode is Mode.LAND and fc.failsafe is FailsafeReason.POSITION_LOST
    assert drain(fc) == [(SEV_CRITICAL, "Mode change denied: no valid position estimate")]
    assert fc.command(Land()) is CommandResult.ACCEPTED and fc.mode is Mode.LAND
    assert fc.failsafe is FailsafeReason.POSITION_LOST  # only a valid estimate ends it


def test_a_lost_attitude_in_the_air_is_the_state_lost_descent():
    fc, _ = hover_then([(0.0, lambda t: ekf(t, flags=TRUTH_FLAGS & ~mav.ESTIMATOR_ATTITUDE))])
    assert fc.fly_blind and fc.failsafe is FailsafeReason.STATE_LOST and fc.mode is Mode.LAND
    assert (SEV_CRITICAL, "State lost: descending") in drain(fc)


def test_a_nan_gyro_in_the_air_lands_and_is_told_once():
    nan_gyro = ((Sensor.GYRO, SensorFault.NON_FINITE),)
    fc, _ = hover_then([(0.0, lambda t: ekf(t, unhealthy=nan_gyro)), (0.5, lambda t: ekf(t, unhealthy=nan_gyro))])
    assert fc.mode is Mode.LAND and fc.failsafe is FailsafeReason.IMU_FAILURE and not fc.fly_blind
    assert drain(fc) == [(SEV_CRITICAL, "Gyro: invalid (NaN) data"), (SEV_INFO, "Mode AUTO.LAND"),
                         (SEV_CRITICAL, "IMU failure: AUTO.LAND")]


def test_a_disturbed_magnetometer_is_reported_and_the_flight_goes_on():
    mag = ((Sensor.MAG, SensorFault.REJECTED),)
    fc, _ = hover_then([(0.0, lambda t: ekf(t, unhealthy=mag)), (2.0, lambda t: ekf(t))])
    assert fc.mode is Mode.HOLD and fc.failsafe is None
    assert drain(fc) == [(SEV_WARNING, "Compass: rejected by the estimator"), (SEV_INFO, "Compass: healthy again")]


def test_on_the_ground_a_bad_estimate_changes_no_mode_and_blocks_the_takeoff():
    fc = landed_fc(truth_status)
    assert fc.command(Arm()) is CommandResult.ACCEPTED
    fc.on_estimator_status(ekf(100.0, eph=20.0, unhealthy=GPS_LOST))
    assert fc.mode is Mode.HOLD and fc.failsafe is None and not fc.fly_blind
    assert fc.command(Takeoff(5.0)) is CommandResult.DENIED
    assert fc.command(SetMode(Mode.TAKEOFF)) is CommandResult.DENIED
    assert (SEV_CRITICAL, "Takeoff denied: local position estimate invalid") in drain(fc)


def test_disarming_clears_the_estimator_failsafes():
    fc, _ = hover_then([(0.0, lambda t: ekf(t, eph=20.0, unhealthy=GPS_LOST))])
    fc.disarm("test")
    assert not fc.fly_blind and fc.failsafe is None


def test_com_pos_fs_eph_is_a_ranged_parameter_applied_live():
    fc = FlightController(load_config())
    store = ParamStore(fc.cfg)
    assert store.get("COM_POS_FS_EPH") == pytest.approx(5.0)
    with pytest.raises(ParamError):
        store.set("COM_POS_FS_EPH", 401.0)
    fc.reconfigure(store.set("COM_POS_FS_EPH", 20.0))
    assert fc.health.eph_m == pytest.approx(20.0)
