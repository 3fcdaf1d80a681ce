"""Sensor faults flown through the SITL stack (sim and fc processes, lockstep, loopback).

On the truth estimator a fault reaches the fc's HIL_SENSOR in its window and nowhere else, and the estimate
ignores it (the truth comes from HIL_STATE_QUATERNION). On the onboard EKF (the default) the failsafes follow:
a GPS loss dead-reckons then descends, a NaN gyro lands, and each stuck sensor takes PX4's failsafe.
"""

from __future__ import annotations

import math

import pytest

from fc.contracts.mav import mav
from sim.app.harness import running_stack

NAN_GYRO = "{type: nan, sensor: gyro, start_s: 2.0, duration_s: 0.5}"
MAG_DISTURBANCE = "{type: mag_disturbance, start_s: 3.0, duration_s: 1.0, field_ned_gauss: [0.3, 0.0, 0.0]}"


def set_interval(gcs, name, interval_us):
    msgid = getattr(mav, f"MAVLINK_MSG_ID_{name}")
    assert gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, msgid, interval_us).result == 0


def test_faults_from_the_sim_option_reach_the_fcs_sensor_sample_in_their_windows_only(tmp_path):
    with running_stack(tmp_path, sim_args=("--fault", NAN_GYRO, "--fault", MAG_DISTURBANCE),
                       fc_args=("--estimator", "truth")) as (_stack, gcs):
        set_interval(gcs, "HIGHRES_IMU", 20_000)
        samples = []
        while not samples or samples[-1].time_usec < 4_500_000:
            samples.append(gcs.wait("HIGHRES_IMU", timeout_s=30.0))
        nan_w = [m for m in samples if 2.0 <= m.time_usec * 1e-6 < 2.5]
        mag_w = [m for m in samples if 3.0 <= m.time_usec * 1e-6 < 4.0]
        calm = [m for m in samples if m.time_usec * 1e-6 < 1.9 or 2.6 <= m.time_usec * 1e-6 < 2.9]
        assert nan_w and mag_w and calm
        assert all(math.isnan(m.xgyro) and math.isnan(m.zgyro) and math.isfinite(m.xacc) for m in nan_w)
        assert all(math.isfinite(m.xgyro) for m in calm + mag_w)
        x_calm = calm[-1].xmag
        assert all(m.xmag == pytest.approx(x_calm + 0.3, abs=1e-4) for m in mag_w)  # at rest, heading North
        # the truth's estimate ignores the sensors: still ready to arm
        status = gcs.wait("SYS_STATUS")
        assert status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK
        est = gcs.wait("ESTIMATOR_STATUS", timeout_s=10.0)
        assert est.flags & mav.ESTIMATOR_POS_HORIZ_ABS and est.pos_horiz_accuracy == 0.0


def hover(gcs, alt_amsl_m=498.0):
    gcs.wait_armable()
    assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
    assert gcs.command(mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, alt_amsl_m).result == 0
    gcs.wait("LOCAL_POSITION_NED", lambda m: m.z < -9.5, 120.0)


def texts_until(gcs, needle, timeout_s):
    seen = []
    while True:
        m = gcs.wait("STATUSTEXT", timeout_s=timeout_s)
        seen.append(m.text)
        if needle in m.text:
            return seen


def test_a_gps_loss_in_a_hover_dead_reckons_then_descends_and_disarms(tmp_path):
    loss = "{type: gps_loss, start_s: 25.0, duration_s: 600.0}"
    with running_stack(tmp_path, sim_args=("--fault", loss), fc_args=("--estimator", "ekf")) as (_stack, gcs):
        hover(gcs)
        seen = texts_until(gcs, "Position estimate lost: descending", 120.0)
        assert any("GNSS data fusion stopped" in t for t in seen)
        gcs.wait("HEARTBEAT", lambda hb: not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED, 180.0)


def test_a_nan_gyro_in_a_hover_is_reported_and_lands(tmp_path):
    nan = "{type: nan, sensor: gyro, start_s: 25.0, duration_s: 1.0}"  # long enough to be judged, then back
    with running_stack(tmp_path, sim_args=("--fault", nan), fc_args=("--estimator", "ekf")) as (_stack, gcs):
        hover(gcs)
        seen = texts_until(gcs, "Gyro", 120.0)
        assert any("Gyro" in t for t in seen)
        gcs.wait("HEARTBEAT", lambda hb: not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED, 180.0)


# Stuck sensors (PX4's stale-data test): judged only on a sensor seen noisy while still, so these fly with the
# sim's sensor noise on (an ideal sensor repeats itself legitimately: tests/fc/estimation/test_ekf.py)
@pytest.mark.parametrize("sensor, word", [("gyro", "Gyro"), ("accel", "Accel")])
def test_a_stuck_gyro_or_accel_in_a_hover_is_reported_and_lands(tmp_path, sensor, word):
    stuck = f"{{type: stuck, sensor: {sensor}, start_s: 25.0, duration_s: 1.0}}"  # as the NaN gyro: judged, then back
    with running_stack(tmp_path, sim_args=("--fault", stuck), fc_args=("--estimator", "ekf"),
                       noise=True) as (_stack, gcs):
        hover(gcs)
        seen = texts_until(gcs, f"{word}: stuck", 120.0)
        seen += texts_until(gcs, "IMU failure", 30.0)
        assert not any("Baro" in t or "Compass" in t for t in seen)  # no false positive beside it
        gcs.wait("HEARTBEAT", lambda hb: not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED, 180.0)


def test_a_stuck_baro_in_a_hover_is_reported_and_the_height_comes_from_gps(tmp_path):
    stuck = "{type: stuck, sensor: baro, start_s: 25.0, duration_s: 600.0}"
    with running_stack(tmp_path, sim_args=("--fault", stuck), fc_args=("--estimator", "ekf"),
                       noise=True) as (_stack, gcs):
        hover(gcs)
        texts_until(gcs, "Baro: stuck", 120.0)
        status = gcs.wait("SYS_STATUS")
        assert not status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
        # still flying, on GPS height: the hold at 10 m keeps its height for 20 s more
        t0 = gcs.wait("LOCAL_POSITION_NED").time_boot_ms
        while True:
            m = gcs.wait("LOCAL_POSITION_NED", timeout_s=30.0)
            assert -12.0 < m.z < -8.0
            if m.time_boot_ms - t0 > 20_000:
                break
        hb = gcs.wait("HEARTBEAT")
        assert hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED


def test_a_stuck_gps_in_a_hover_is_a_gps_loss_then_descends(tmp_path):
    stuck = "{type: stuck, sensor: gps, start_s: 25.0, duration_s: 600.0}"
    with running_stack(tmp_path, sim_args=("--fault", stuck), fc_args=("--estimator", "ekf"),
                       noise=True) as (_stack, gcs):
        hover(gcs)
        seen = texts_until(gcs, "Position estimate lost: descending", 120.0)
        assert any("GPS: stuck" in t for t in seen) and any("GNSS data fusion stopped" in t for t in seen)
        gcs.wait("HEARTBEAT", lambda hb: not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED, 180.0)


def test_a_stuck_mag_warns_and_a_stuck_sensor_refuses_arming(tmp_path):
    stuck = "{type: stuck, sensor: mag, start_s: 8.0, duration_s: 600.0}"  # on the ground, after the alignment
    with running_stack(tmp_path, sim_args=("--fault", stuck), fc_args=("--estimator", "ekf"),
                       noise=True) as (_stack, gcs):
        texts_until(gcs, "Compass: stuck", 60.0)
        status = gcs.wait("SYS_STATUS")
        assert not status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_3D_MAG
        assert not status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK
        ack = gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert ack.result == mav.MAV_RESULT_TEMPORARILY_REJECTED
        texts_until(gcs, "Preflight Fail: Compass stuck", 10.0)
