"""The onboard EKF fed by the sim's own sensor models on a kinematic flight: alignment, consistency (NEES within
its chi-square bounds over seeded runs), gating of a GPS jump, a positive definite covariance, bad input, the
output predictor and the gyro low-pass."""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Iterator

import numpy as np
import pytest

from fc.contracts.estimate_error import EstimateError, attitude_error_vec
from fc.contracts.estimator_status import EstimatorKind, Sensor, SensorFault
from fc.contracts.geometry import euler_from_quat
from fc.contracts.mav import mav
from fc.estimation.config import EkfConfig
from fc.estimation.ekf import Ekf, GyroLowPass, Phase
from fc.estimation.estimator import HomeOrigin
from sim.plant.kinematic import KinematicFlight, KinematicSample
from sim.plant.sensors import GpsSample, SensorConfig, Sensors

RATE_HZ = 500.0
CFG = EkfConfig()


def feed(ekf: Ekf, k: KinematicSample, gps: GpsSample | None = None) -> None:
    """One period's frames in the sim's order: HIL_GPS (if any), then HIL_SENSOR."""
    g = k.gps if gps is None else gps
    if g is not None:
        ekf.update_gps(k.t_us, g.fix_type, g.lat_degE7, g.lon_degE7, g.alt_mm, (g.vn_cm_s, g.ve_cm_s, g.vd_cm_s))
    i = k.imu
    ekf.update_sensor(k.t_us, (i[0], i[1], i[2]), (i[3], i[4], i[5]), (i[6], i[7], i[8]), i[11])


def flight(seed: int, duration_s: float, *, still_s: float = 4.0, yaw0_rad: float = 0.0,
           accel_bias: tuple[float, float, float] = (0.0, 0.0, 0.0),
           gyro_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Iterator[KinematicSample]:
    sensors = Sensors(SensorConfig(seed=seed, accel_bias_frd_m_s2=accel_bias, gyro_bias_frd_rad_s=gyro_bias), RATE_HZ)
    return KinematicFlight(still_s=still_s, yaw0_rad=yaw0_rad).samples(sensors, RATE_HZ, duration_s)


def error9(k: KinematicSample, ekf: Ekf) -> np.ndarray:
    """Attitude (NED rotation vector), velocity and position errors, truth minus the filter's estimate (the state
    its covariance describes; the output predictor's lags its corrections by design)."""
    st = ekf.filter_state()
    assert st is not None
    return np.array((*attitude_error_vec(k.q_wxyz, st.q_wxyz),
                     *(np.array(k.v_ned_m_s) - st.v_ned_m_s), *(np.array(k.p_ned_m) - st.p_ned_m)))


def test_aligns_on_the_ground_then_converges_before_it_is_valid() -> None:
    # GIVEN a vehicle at rest heading 120 deg; WHEN the filter reads it
    ekf = Ekf(CFG, HomeOrigin())
    yaw0 = math.radians(120.0)
    seen_aligned = False
    for k in flight(7, 4.0, still_s=100.0, yaw0_rad=yaw0):
        feed(ekf, k)
        t = k.t_us * 1e-6
        if t < CFG.align_s:
            assert ekf.phase is Phase.ALIGNING
        if ekf.phase is not Phase.RUNNING:
            # THEN nothing is flown on and nothing is claimed until it is valid
            assert ekf.state() is None
            assert ekf.status().flags == 0
            assert not ekf.status().attitude_ok
            seen_aligned |= ekf.phase is Phase.CONVERGING
    assert seen_aligned
    assert ekf.phase is Phase.RUNNING
    st = ekf.state()
    assert st is not None
    roll, pitch, yaw = euler_from_quat(st.q_wxyz)
    assert abs(math.degrees(roll)) < 0.3 and abs(math.degrees(pitch)) < 0.3
    assert abs(math.degrees(math.remainder(yaw - yaw0, 2 * math.pi))) < 1.0
    assert math.dist(st.p_ned_m, (0.0, 0.0, 0.0)) < 1.0
    assert math.hypot(*st.v_ned_m_s) < 0.1
    status = ekf.status()
    assert status.kind is EstimatorKind.EKF
    assert status.attitude_ok and status.local_position_ok and status.global_position_ok
    assert 0.0 < status.pos_horiz_accuracy_m < CFG.gps_p_noise and 0.0 < status.pos_vert_accuracy_m < 1.0


def test_does_not_align_while_moving() -> None:
    ekf = Ekf(CFG, HomeOrigin())
    for k in flight(1, 6.0, still_s=0.0):
        feed(ekf, k)
    assert ekf.phase is Phase.ALIGNING and ekf.state() is None


def _chi2_bounds(dof: int, p: float) -> tuple[float, float]:
    """Two-sided (1 - p) interval of a chi-square with `dof` degrees of freedom (Wilson-Hilferty)."""
    z = {0.01: 2.5758, 0.05: 1.96}[p]
    c = 2.0 / (9.0 * dof)
    return dof * (1.0 - c - z * math.sqrt(c)) ** 3, dof * (1.0 - c + z * math.sqrt(c)) ** 3


def test_consistent_nees_over_seeded_flights() -> None:
    # GIVEN 20 seeded flights (sensor noise seed, and turn-on biases drawn per seed: the gyro's on every axis, the
    # accelerometer's on the body's vertical axis, the one the filter learns in level flight, as PX4's: the
    # horizontal ones are calibrated away, test_a_horizontal_accelerometer_bias_is_a_bounded_tilt); the errors are
    # sampled at 2 Hz from 1 s after the filter turned valid
    runs = 20
    rng = np.random.default_rng(2026)
    nees: list[list[float]] = []
    err = EstimateError()
    for seed in range(runs):
        ekf = Ekf(CFG, HomeOrigin())
        ab = (0.0, 0.0, float(rng.normal(0.0, 0.1, 3)[2]))
        gb = tuple(float(x) for x in rng.normal(0.0, 0.02, 3))
        row = []
        for k in flight(seed, 10.0, accel_bias=ab, gyro_bias=gb):  # type: ignore[arg-type]
            feed(ekf, k)
            if k.t_us >= 4_000_000 and k.t_us % 500_000 == 0:
                e = error9(k, ekf)
                row.append(float(e @ np.linalg.solve(ekf.P[:9, :9], e)))
                st = ekf.state()
                assert st is not None
                err.add(k.p_ned_m, k.v_ned_m_s, k.q_wxyz, st.p_ned_m, st.v_ned_m_s, st.q_wxyz)
        nees.append(row)
    a = np.array(nees)  # runs x times
    anees_t = a.mean(axis=0)  # ensemble average per time: chi2(9 runs) / runs
    lo, hi = _chi2_bounds(9 * runs, 0.01)
    lo, hi = lo / runs, hi / runs
    inside = float(np.mean((anees_t > lo) & (anees_t < hi)))
    # THEN the ensemble NEES is mostly within the 99 % interval and its mean within it
    assert lo < float(anees_t.mean()) < hi, (anees_t.mean(), lo, hi)
    assert inside >= 0.8, f"{inside}: {anees_t.round(2)}"
    # and the error stays small with these biases (the tilt takes the yawing to tell from the accelerometer's)
    r = err.result()
    assert r["pos_rms_m"] < 0.5 and r["att_rms_deg"] < 1.5, r


def test_a_horizontal_accelerometer_bias_is_a_bounded_tilt() -> None:
    # GIVEN an uncalibrated horizontal accelerometer bias (0.1 m/s^2 forward); WHEN the filter flies the weaving
    # flight THEN, its horizontal bias not learned (PX4's observability test), the tilt is off by about b / g and
    # no more (0.58 deg), the heading by that through the field's inclination, and the biases learned stay put
    err = EstimateError()
    ekf = Ekf(CFG, HomeOrigin())
    for k in flight(4, 10.0, accel_bias=(0.1, 0.0, 0.0)):
        feed(ekf, k)
        st = ekf.state()
        if k.t_us >= 4_000_000 and st is not None:
            err.add(k.p_ned_m, k.v_ned_m_s, k.q_wxyz, st.p_ned_m, st.v_ned_m_s, st.q_wxyz)
    r = err.result()
    assert r["att_rms_deg"] < 1.5 and r["pos_rms_m"] < 0.5, r
    assert ekf.ba[0] == 0.0 and ekf.ba[1] == 0.0  # not learned in level flight


def test_default_sensors_meet_the_goals() -> None:
    # GIVEN the sim's default sensors (noise, no bias), three seeds of the weaving flight
    err = EstimateError()
    for seed in range(3):
        ekf = Ekf(CFG, HomeOrigin())
        for k in flight(seed, 10.0):
            feed(ekf, k)
            st = ekf.state()
            if k.t_us >= 4_000_000 and st is not None:
                err.add(k.p_ned_m, k.v_ned_m_s, k.q_wxyz, st.p_ned_m, st.v_ned_m_s, st.q_wxyz)
    # THEN position RMS < 0.5 m and attitude RMS < 1 deg (issue 14's goals)
    r = err.result()
    assert r["pos_rms_m"] < 0.5 and r["att_rms_deg"] < 1.0 and r["vel_rms_m_s"] < 0.1, r


def test_a_20_m_gps_jump_is_rejected_counted_and_moves_nothing() -> None:
    # GIVEN two filters on the same flight, one of them seeing GPS jump 20 m North for 0.5 s at t = 8 s
    clean, glitched = Ekf(CFG, HomeOrigin()), Ekf(CFG, HomeOrigin())
    deg_e7_per_m = math.degrees(1.0 / 6_378_137.0) * 1e7
    ratios: list[float] = []
    apart_m = 0.0
    for k in flight(3, 10.0):
        feed(clean, k)
        g = k.gps
        if g is not None and 8.0 <= k.t_us * 1e-6 < 8.5:
            feed(glitched, k, g._replace(lat_degE7=g.lat_degE7 + round(20.0 * deg_e7_per_m)))
            ratios.append(glitched.status().pos_horiz_ratio)
            assert glitched.status().flags & mav.ESTIMATOR_GPS_GLITCH
        else:
            feed(glitched, k)
        a, b = clean.state(), glitched.state()
        if a is not None and b is not None:
            apart_m = max(apart_m, math.dist(a.p_ned_m, b.p_ned_m))
    # THEN every jumped sample failed its gate (test ratio > 1) and was counted, the glitch flag cleared after,
    # and the estimate never moved more than a few centimetres from the clean filter's
    assert len(ratios) == 5 and min(ratios) > 1.0
    assert dict(glitched.status().rejected).get(Sensor.GPS) == 5
    assert dict(clean.status().rejected).get(Sensor.GPS, 0) == 0
    assert not glitched.status().flags & mav.ESTIMATOR_GPS_GLITCH
    assert apart_m < 0.05


def test_a_gps_offset_that_stays_is_believed_after_the_no_aiding_timeout() -> None:
    # GIVEN GPS moved 20 m North for good at t = 6 s (PX4: rejected until EKF2_NOAID_TOUT, then reset to it)
    ekf = Ekf(CFG, HomeOrigin())
    deg_e7_per_m = math.degrees(1.0 / 6_378_137.0) * 1e7
    for k in flight(4, 6.0 + CFG.noaid_tout_s + 1.0):
        g = k.gps
        if g is not None and k.t_us >= 6_000_000:
            g = g._replace(lat_degE7=g.lat_degE7 + round(20.0 * deg_e7_per_m))
        feed(ekf, k, g)
        st = ekf.state()
        assert st is not None or k.t_us < 4_000_000
        if st is not None and k.t_us < 6_000_000 + (CFG.noaid_tout_s - 0.2) * 1e6:
            assert abs(st.p_ned_m[0] - k.p_ned_m[0]) < 1.0  # THEN first held off by the gate
    st = ekf.state()
    assert st is not None
    assert ekf.resets[Sensor.GPS] == 1 and abs(st.p_ned_m[0] - (k.p_ned_m[0] + 20.0)) < 1.5  # then taken


def test_covariance_stays_symmetric_positive_definite() -> None:
    ekf = Ekf(CFG, HomeOrigin())
    checked = 0
    for k in flight(11, 12.0, accel_bias=(0.1, -0.1, 0.05), gyro_bias=(0.01, -0.02, 0.01)):
        feed(ekf, k)
        if ekf.phase is not Phase.ALIGNING and k.t_us % 10_000 == 0:  # every filter cycle
            P = ekf.P
            assert np.array_equal(P, P.T)
            assert float(np.linalg.eigvalsh(P).min()) > 0.0
            checked += 1
    assert checked > 800


def test_bad_samples_are_counted_and_change_nothing() -> None:
    ekf = Ekf(CFG, HomeOrigin())
    samples = list(flight(5, 4.0))
    for k in samples[:-1]:
        feed(ekf, k)
    before = ekf.state()
    assert before is not None
    k = samples[-1]
    nan = math.nan
    ekf.update_sensor(k.t_us, (nan, 0.0, -9.81), (0.0, 0.0, 0.0), None, nan)
    ekf.update_sensor(k.t_us, (0.0, 0.0, -9.81), (math.inf, 0.0, 0.0), None, nan)
    assert ekf.state() == before
    assert ekf.bad_samples[Sensor.ACCEL] == 1 and ekf.bad_samples[Sensor.GYRO] == 1
    assert (Sensor.ACCEL, SensorFault.NON_FINITE) in ekf.status().unhealthy
    ekf.update_sensor(k.t_us, (0.0, 0.0, 1e30), (0.0, 0.0, 0.0), None, nan)  # finite, absurd
    # good IMU, absurd mag and baro, at the last sample's time (nothing to integrate): counted, nothing moves
    ekf.update_sensor(samples[-2].t_us, (0.0, 0.0, -9.81), (0.0, 0.0, 0.0), (1e9, 0.0, 0.0), 1e9)
    assert ekf.bad_samples[Sensor.ACCEL] == 2 and ekf.bad_samples[Sensor.MAG] == 1
    assert ekf.bad_samples[Sensor.BARO] == 1
    ekf.update_gps(k.t_us, 3, 2_000_000_000, 0, 0, (0, 0, 0))  # off the globe
    ekf.update_gps(k.t_us + 60_000_000, 3, 473977420, 85455940, 488000, (0, 0, 0))  # a minute off the IMU's clock
    assert ekf.bad_samples[Sensor.GPS] == 2
    assert ekf.state() == before
    ekf.update_gps(k.t_us, 1, 0, 0, 0, (0, 0, 0))  # no 3D fix: ignored
    feed(ekf, k)
    assert ekf.state() is not None and ekf.state() != before


@pytest.mark.parametrize("field", ["xmag", "baro"])
def test_a_non_finite_mag_or_baro_is_skipped_alone(field: str) -> None:
    ekf = Ekf(CFG, HomeOrigin())
    for k in flight(6, 3.5):
        i = k.imu
        mag = (i[6], i[7], i[8]) if field != "xmag" or k.t_us < 3_200_000 else (math.nan, i[7], i[8])
        baro = i[11] if field != "baro" or k.t_us < 3_200_000 else math.inf
        if k.gps is not None:
            g = k.gps
            ekf.update_gps(k.t_us, g.fix_type, g.lat_degE7, g.lon_degE7, g.alt_mm, (g.vn_cm_s, g.ve_cm_s, g.vd_cm_s))
        ekf.update_sensor(k.t_us, (i[0], i[1], i[2]), (i[3], i[4], i[5]), mag, baro)
    sensor = Sensor.MAG if field == "xmag" else Sensor.BARO
    assert ekf.bad_samples[sensor] == 150 and ekf.state() is not None


def test_new_gates_apply_from_the_next_cycle():
    # GIVEN a running filter WHEN its GPS position gate is set to 1 SD (EKF2_GPS_P_GATE) THEN ordinary GPS noise
    # fails it (counted), as a 20 m jump fails the default 5 SD
    import dataclasses

    ekf = Ekf(CFG, HomeOrigin())
    samples = list(flight(8, 10.0))
    for k in samples[:3000]:
        feed(ekf, k)
    assert dict(ekf.status().rejected).get(Sensor.GPS, 0) == 0
    ekf.configure(dataclasses.replace(CFG, gps_p_gate=1.0, gps_p_noise=0.01))
    for k in samples[3000:]:
        feed(ekf, k)
    assert dict(ekf.status().rejected).get(Sensor.GPS, 0) > 5


# ---------------------------------------------------------------------- stuck sensors (PX4's stale-data test)
def test_the_stale_check_counts_px4s_hundred_values_over_the_axes() -> None:
    from fc.estimation.ekf import STALE_VALUE_COUNT, StaleCheck

    for n_values, samples in ((3, 34), (1, 101), (6, 17)):
        chk = StaleCheck(n_values)
        chk.noisy = True
        assert not chk.put(1.0, 2.0, 3.0)  # the first sample starts the run
        verdicts = [chk.put(1.0, 2.0, 3.0) for _ in range(samples)]
        assert verdicts == [False] * (samples - 1) + [True]  # stale once more than 100 values repeated
        assert n_values * samples > STALE_VALUE_COUNT >= n_values * (samples - 1)
        assert not chk.put(1.0, 2.0, 3.0 + 1e-12)  # one value changing in its last bit clears it (PX4 does)
    ideal = StaleCheck(3)  # never seen noisy: an ideal sensor is never judged stuck
    assert not any(ideal.put(0.0, 0.0, -9.81) for _ in range(1000))


def test_the_stale_check_learns_noise_only_while_still() -> None:
    from fc.estimation.ekf import StaleCheck

    noisy, ideal = StaleCheck(3), StaleCheck(3)
    for i in range(100):
        noisy.put(0.001 * (i % 7), 0.0, 0.0)
        noisy.learn()
        ideal.put(0.0, 0.0, 0.0)
        ideal.learn()
    noisy.end_learning()
    ideal.end_learning()
    assert noisy.noisy and not ideal.noisy
    noisy.forget()  # a new sim: learn again
    assert not noisy.noisy


def stuck_flight(sensor: str, *, enabled: bool = True, start_s: float = 6.0, duration_s: float = 2.0,
                 seconds: float = 10.0) -> tuple[Ekf, list[tuple[float, tuple]]]:
    """A kinematic flight with `sensor` stuck over [start_s, start_s + duration_s): the filter's status per cycle."""
    from fc.contracts.faults import FaultSpec

    fault = FaultSpec("stuck", start_s=start_s, duration_s=duration_s, sensor=sensor)  # type: ignore[arg-type]
    sensors = Sensors(SensorConfig(seed=3, enabled=enabled), RATE_HZ, (fault,))
    ekf = Ekf(CFG, HomeOrigin(), RATE_HZ)
    statuses = []
    cycles = 0
    for k in KinematicFlight(still_s=4.0).samples(sensors, RATE_HZ, seconds):
        feed(ekf, k)
        if ekf.cycles != cycles:
            cycles = ekf.cycles
            statuses.append((k.t_us * 1e-6, ekf.status().unhealthy))
    return ekf, statuses


@pytest.mark.parametrize("sensor", ["gyro", "accel", "mag", "baro", "gps"])
def test_a_stuck_sensor_is_told_stale_not_used_and_clears_when_it_changes_again(sensor: str) -> None:
    ekf, statuses = stuck_flight(sensor)
    s = Sensor(sensor)
    stuck_at = [t for t, unhealthy in statuses if (s, SensorFault.STUCK) in unhealthy]
    assert stuck_at, "never judged stuck"
    # PX4's count: 34 IMU samples (68 ms at 500 Hz), 101 baro samples, 17 GPS fixes (1.7 s at 10 Hz) after the
    # last good sample (the one the stuck sensor repeats: up to a GPS period before the fault)
    delay_s = {"baro": 0.2, "gps": 1.7}.get(sensor, 0.068)
    assert 6.0 + delay_s - 0.12 <= stuck_at[0] <= 6.0 + delay_s + 0.12
    assert stuck_at[-1] < 8.0 + 0.02  # clears once the sensor changes again
    assert ekf.stuck_samples[s] > 0
    assert all(all(f is not SensorFault.STUCK for _, f in unhealthy) for t, unhealthy in statuses if t < 6.0)
    assert ekf.state() is not None and ekf.phase is Phase.RUNNING  # flies on after it


def test_an_ideal_sensor_is_never_stuck_while_still_or_flying() -> None:
    # GIVEN noise-free sensors (the sim's --no-noise): at rest every value repeats bit for bit; WHEN the filter
    # aligns and flies THEN nothing is stuck, not even the gyro actually stuck (it cannot be told from an ideal one)
    for sensor in ("gyro", "baro"):
        ekf, statuses = stuck_flight(sensor, enabled=False)
        assert ekf.phase is Phase.RUNNING
        assert not any(f is SensorFault.STUCK for _, unhealthy in statuses for _, f in unhealthy)


def test_no_stuck_sensor_over_seeded_noisy_flights() -> None:
    for seed in range(5):
        ekf = Ekf(CFG, HomeOrigin())
        for k in flight(seed, 20.0):
            feed(ekf, k)
            assert not any(f is SensorFault.STUCK for _, f in ekf.status().unhealthy)
        assert sum(ekf.stuck_samples.values()) == 0 and ekf.phase is Phase.RUNNING


# ---------------------------------------------------------------------------------------------- output predictor


def test_gyro_low_pass_is_a_unit_gain_butterworth_at_its_cutoff() -> None:
    def amplitude(f_hz: float, cutoff_hz: float = 40.0) -> float:
        lpf = GyroLowPass(RATE_HZ, cutoff_hz)
        out = [lpf.apply(math.sin(2 * math.pi * f_hz * k / RATE_HZ), 1.0, -2.0) for k in range(2000)]
        assert out[-1][1] == pytest.approx(1.0) and out[-1][2] == pytest.approx(-2.0)  # DC passes
        return max(abs(o[0]) for o in out[1000:])

    assert amplitude(2.0) == pytest.approx(1.0, abs=0.01)  # the attitude loop's band passes
    assert amplitude(40.0) == pytest.approx(math.sqrt(0.5), abs=0.02)  # -3 dB at the cutoff
    assert amplitude(200.0) < 0.05  # noise near Nyquist is cut by more than 26 dB
    for off in (0.0, 250.0):  # off: the samples pass as they are
        lpf = GyroLowPass(RATE_HZ, off)
        assert not lpf.on and lpf.apply(0.3, -0.2, 0.1) == (0.3, -0.2, 0.1)


def test_with_no_smoothing_the_output_is_the_filters_state_bit_for_bit() -> None:
    ekf = Ekf(dataclasses.replace(CFG, gyro_cutoff_hz=0.0), HomeOrigin())  # taus 0: the default
    n = 0
    for k in flight(3, 8.0):
        feed(ekf, k)
        if ekf.state() is not None:
            assert ekf.state() == ekf.filter_state()
            n += 1
    assert n > 1000


def test_the_output_tracks_a_correction_of_the_filter_smoothly_and_fully() -> None:
    # GIVEN a filter flying on the output predictor (EKF2_TAU_VEL = EKF2_TAU_POS = 0.1 s; off by default)
    cfg = dataclasses.replace(CFG, tau_vel_s=0.1, tau_pos_s=0.1)
    ekf = Ekf(cfg, HomeOrigin())
    samples = iter(flight(4, 12.0))
    for k in samples:
        feed(ekf, k)
        if k.t_us >= 6_000_000:
            break
    # WHEN the filter's position steps by 1 m North (as a large correction would)
    f, o = ekf.filter_state(), ekf.state()
    assert f is not None and o is not None
    gap0 = f.p_ned_m[0] - o.p_ned_m[0]  # the output's tracking of the filter's own corrections
    ekf.p[0] += 1.0
    gaps, fs, os_ = [], [], []
    for k in samples:
        feed(ekf, k)
        f, o = ekf.filter_state(), ekf.state()
        assert f is not None and o is not None
        gaps.append(f.p_ned_m[0] - o.p_ned_m[0])
        fs.append(f)
        os_.append(o)
    dt = 1.0 / RATE_HZ

    def jumps(states: list) -> list[float]:  # each sample's position change beyond its velocity's, North
        return [abs(b.p_ned_m[0] - a.p_ned_m[0] - 0.5 * (a.v_ned_m_s[0] + b.v_ned_m_s[0]) * dt)
                for a, b in itertools.pairwise(states)]

    # THEN the output follows it at dt / tau per sample, not at once, and has caught up within 6 tau
    assert gaps[0] == pytest.approx((gap0 + 1.0) * (1.0 - dt / cfg.tau_pos_s), abs=0.005)
    caught = round(6.0 * cfg.tau_pos_s * RATE_HZ)
    assert abs(gap0) < 0.05 and abs(gaps[caught]) < 0.05
    # and the filter's own corrections after it (GPS pulling it back, steps at the filter rate) reach it smoothed
    assert max(jumps(os_[caught:])) < 0.5 * max(jumps(fs[caught:]))
