"""How far an estimate was from the truth: the result JSON's `estimate_error` (interfaces.md 8). Pure.

`EstimateError.add(truth, estimate)` once per control step (position [m] and velocity [m/s] NED, attitude as
quaternions FRD -> NED); `result()` gives `pos_rms_m`, `pos_max_m`, `vel_rms_m_s`, `att_rms_deg`, and the maxima
`vel_max_m_s`, `att_max_deg` (all zero without samples, as for the truth estimator). The attitude error is the
angle of q_true * conj(q_est).
"""

from __future__ import annotations

import math

from fc.contracts.types import Quat, Vec3


def attitude_error_vec(q_true: Quat, q_est: Quat) -> Vec3:
    """The rotation vector [rad] (NED) of q_true * conj(q_est): the rotation taking the estimate to the truth."""
    w1, x1, y1, z1 = q_true
    w2, x2, y2, z2 = q_est[0], -q_est[1], -q_est[2], -q_est[3]
    w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    x = w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2
    y = w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2
    z = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(x * x + y * y + z * z)
    if n < 1e-15:
        return (2.0 * x, 2.0 * y, 2.0 * z)
    a = 2.0 * math.atan2(n, w) / n
    return (a * x, a * y, a * z)


class EstimateError:
    """Running RMS and maximum of the estimate's error against the truth."""

    __slots__ = ("_att2", "_att_max2", "_n", "_pos2", "_pos_max", "_vel2", "_vel_max2")

    def __init__(self) -> None:
        self._n = 0
        self._pos2 = 0.0
        self._vel2 = 0.0
        self._att2 = 0.0
        self._pos_max = 0.0
        self._vel_max2 = 0.0
        self._att_max2 = 0.0

    def add(self, p_true: Vec3, v_true: Vec3, q_true: Quat, p_est: Vec3, v_est: Vec3, q_est: Quat) -> None:
        e2 = (p_true[0] - p_est[0]) ** 2 + (p_true[1] - p_est[1]) ** 2 + (p_true[2] - p_est[2]) ** 2
        self._pos2 += e2
        self._pos_max = max(self._pos_max, math.sqrt(e2))
        ev2 = (v_true[0] - v_est[0]) ** 2 + (v_true[1] - v_est[1]) ** 2 + (v_true[2] - v_est[2]) ** 2
        self._vel2 += ev2
        self._vel_max2 = max(self._vel_max2, ev2)
        ax, ay, az = attitude_error_vec(q_true, q_est)
        ea2 = ax * ax + ay * ay + az * az
        self._att2 += ea2
        self._att_max2 = max(self._att_max2, ea2)
        self._n += 1

    @property
    def samples(self) -> int:
        return self._n

    def result(self) -> dict[str, float]:
        """The `estimate_error` object (zeros without samples)."""
        n = self._n
        if n == 0:
            return {"pos_rms_m": 0.0, "pos_max_m": 0.0, "vel_rms_m_s": 0.0, "att_rms_deg": 0.0,
                    "vel_max_m_s": 0.0, "att_max_deg": 0.0}
        return {"pos_rms_m": math.sqrt(self._pos2 / n), "pos_max_m": self._pos_max,
                "vel_rms_m_s": math.sqrt(self._vel2 / n), "att_rms_deg": math.degrees(math.sqrt(self._att2 / n)),
                "vel_max_m_s": math.sqrt(self._vel_max2), "att_max_deg": math.degrees(math.sqrt(self._att_max2))}
