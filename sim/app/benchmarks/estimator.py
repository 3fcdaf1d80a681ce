"""The onboard EKF's cost and an in-process flight on it: `estimator_us` and `inprocess_ekf_steps_per_s` of
`quadsitl bench`. I/O shell (wall clocks).

`estimator_us` times the EKF alone (`update_gps` when a GPS sample comes, `update_sensor`, `state()`) on the sim's
sensor samples of a weaving flight (sim/plant/kinematic.py), made beforehand so that only the filter is timed;
each figure is per IMU sample averaged over one filter cycle (the filter-rate work shared out over the samples
of its cycle), p50 and p99 over the cycles. `inprocess_ekf_steps_per_s` is `inprocess_steps_per_s` flown on the
EKF: each step makes the sensor frame, feeds the filter and steps the FlightController on its estimate.
"""

from __future__ import annotations

import time

import numpy as np

from fc.config.tree import load_config
from fc.estimation.ekf import Ekf
from fc.estimation.estimator import HomeOrigin
from sim.plant.kinematic import KinematicFlight
from sim.plant.sensors import SensorConfig, Sensors


def estimator_us(cycles: int = 4000) -> tuple[float, float]:
    """p50 and p99 [us] of the EKF's cost per IMU sample, averaged over each filter cycle."""
    cfg = load_config()
    rate = cfg.control_rate_hz
    per_cycle = max(1, round(rate / cfg.ekf.filter_rate_hz))
    still_s = 4.0
    duration = still_s + cycles * per_cycle / rate
    frames = list(KinematicFlight(still_s=still_s).samples(Sensors(SensorConfig(seed=1), rate), rate, duration))
    ekf = Ekf(cfg.ekf, HomeOrigin(), rate)
    clock = time.perf_counter_ns
    samples = np.zeros(len(frames))
    for n, k in enumerate(frames):
        g, i = k.gps, k.imu
        t0 = clock()
        if g is not None:
            ekf.update_gps(k.t_us, g.fix_type, g.lat_degE7, g.lon_degE7, g.alt_mm, (g.vn_cm_s, g.ve_cm_s, g.vd_cm_s))
        ekf.update_sensor(k.t_us, (i[0], i[1], i[2]), (i[3], i[4], i[5]), (i[6], i[7], i[8]), i[11])
        ekf.state()
        samples[n] = clock() - t0
    first = round(still_s * rate)  # from the weaving on (aligned, valid)
    us = samples[first:first + cycles * per_cycle].reshape(-1, per_cycle).mean(axis=1) / 1000.0
    return float(np.percentile(us, 50)), float(np.percentile(us, 99))


def inprocess_ekf_steps_per_s(steps: int = 20_000) -> float:
    """Control steps per wall second of the full FlightController hovering at 10 m on the EKF (sensors made,
    filter fed, controller stepped on the estimate; NT-ST-SMC, 500 Hz, two 1 kHz physics steps per step)."""
    from sim.app.benchmarks.estimate_error import hovering_on_ekf

    one = hovering_on_ekf("nt_st_smc")
    t0 = time.perf_counter()
    for _ in range(steps):
        one()
    return steps / (time.perf_counter() - t0)
