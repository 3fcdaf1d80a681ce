"""A smooth kinematic flight (position, attitude and their derivatives in closed form) and the sensor samples
the sim's models make of it: the estimator's tests and benchmark feed on it without a plant or a controller.
Pure.

`KinematicFlight(still_s)`: at rest on the ground at the origin (heading `yaw0_rad`) for `still_s`, then a
climbing, weaving flight with roll, pitch and yaw swinging (a few tens of degrees, body rates up to about 1 rad/s).
`samples(sensors, rate_hz, duration_s)` yields, per IMU period, the truth and the HIL_SENSOR / HIL_GPS
samples the simulator would send (the same `Sensors` models and GPS schedule as `python -m sim`).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import NamedTuple

from fc.contracts.geometry import quat_from_euler, rotate_inv
from fc.contracts.types import G_M_S2, Quat, Vec3
from sim.plant.sensors import GpsSample, ImuSample, Sensors


class KinematicSample(NamedTuple):
    t_us: int
    p_ned_m: Vec3
    v_ned_m_s: Vec3
    q_wxyz: Quat
    w_frd_rad_s: Vec3
    imu: ImuSample
    gps: GpsSample | None


def _smooth(t: float, t0: float, ramp_s: float) -> float:
    """0 before t0, 1 after t0 + ramp_s, a C2 blend between."""
    if t <= t0:
        return 0.0
    x = min((t - t0) / ramp_s, 1.0)
    return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)


class KinematicFlight:
    """p(t), attitude(t) in closed form (derivatives by central differences of the closed form)."""

    def __init__(self, still_s: float = 4.0, ramp_s: float = 2.0, scale: float = 1.0, yaw0_rad: float = 0.0) -> None:
        self.yaw0_rad = yaw0_rad
        self.still_s = still_s
        self.ramp_s = ramp_s
        self.scale = scale

    def pose(self, t: float) -> tuple[Vec3, Vec3]:
        """Position NED [m] and (roll, pitch, yaw) [rad] at t [s]."""
        b = _smooth(t, self.still_s, self.ramp_s)
        u = max(t - self.still_s, 0.0)
        k = self.scale
        p = (b * k * 4.0 * math.sin(0.4 * u), b * k * 3.0 * (1.0 - math.cos(0.3 * u)), -b * (2.0 + 0.5 * u))
        eta = (b * k * 0.25 * math.sin(1.1 * u), b * k * 0.2 * math.sin(0.9 * u + 1.0),
               self.yaw0_rad + b * k * 1.0 * math.sin(0.35 * u))
        return p, eta

    def at(self, t: float) -> tuple[Vec3, Vec3, Vec3, Quat, Vec3]:
        """(p, v, a) NED, q FRD -> NED, body rates FRD at t."""
        h = 1e-4
        (p0, e0), (p1, e1), (pm, em) = self.pose(t), self.pose(t + h), self.pose(t - h)
        v = tuple((p1[i] - pm[i]) / (2 * h) for i in range(3))
        a = tuple((p1[i] - 2 * p0[i] + pm[i]) / (h * h) for i in range(3))
        q0, q1, qm = quat_from_euler(*e0), quat_from_euler(*e1), quat_from_euler(*em)
        # w_body = 2 conj(q) dq/dt (vector part)
        dq = tuple((q1[i] - qm[i]) / (2 * h) for i in range(4))
        w_, x, y, z = q0
        wb = (2 * (w_ * dq[1] - x * dq[0] - y * dq[3] + z * dq[2]),
              2 * (w_ * dq[2] + x * dq[3] - y * dq[0] - z * dq[1]),
              2 * (w_ * dq[3] - x * dq[2] + y * dq[1] - z * dq[0]))
        return p0, (v[0], v[1], v[2]), (a[0], a[1], a[2]), q0, wb

    def samples(self, sensors: Sensors, rate_hz: float, duration_s: float,
                alt0_m: float | None = None) -> Iterator[KinematicSample]:
        """The sim's frames of each IMU period: GPS when a GPS tick falls in it (as sim/__main__ SimWorld), with
        the sensors' faults (`Sensors.faulted`) applied at each period's sim time."""
        period_us = round(1e6 / rate_hz)
        gp = sensors.gps_period_us
        alt0 = sensors.config.home_alt_m if alt0_m is None else alt0_m
        for k in range(math.ceil(duration_s * rate_hz)):
            t_us = k * period_us
            p, v, a, q, w = self.at(t_us * 1e-6)
            f = rotate_inv(q, (a[0], a[1], a[2] - G_M_S2))
            tick = t_us // gp != (t_us - period_us) // gp
            if sensors.faulted:  # the faults at this period's sim time, as the sim's
                t_s = t_us * 1e-6
                gps = sensors.faulted_gps(t_s, p, v) if tick else None
                yield KinematicSample(t_us, p, v, q, w, sensors.faulted_imu(t_s, q, w, f, alt0 - p[2]), gps)
                continue
            gps = sensors.gps(p, v) if tick else None
            yield KinematicSample(t_us, p, v, q, w, sensors.imu(q, w, f, alt0 - p[2]), gps)
