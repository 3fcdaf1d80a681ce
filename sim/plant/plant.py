"""The simulated quadrotor: motor lag, mixer, RK4 rigid body, disturbances, ground (control.md 1). Pure.

One `Plant.step(u, dt_s)` is: motor lag (exact ZOH of a first-order lag towards O_c = u O_max), forward
mixer, one RK4 step with the wrench and the disturbance held over the step, then ground contact on the plane
D = 0. The hot path uses plain floats and hoisted constants (about 10 us per `step` in CPython 3.11).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence

from fc.contracts.geometry import euler_from_quat
from fc.contracts.types import G_M_S2, ZERO3, Quat, Vec3, VehicleModel, VehicleState
from sim.plant.disturbances import Disturbance
from sim.plant.dynamics import State, Wrench, body_coefficients, derivative, rk4_step

log = logging.getLogger(__name__)


def _clip_commands(u1: float, u2: float, u3: float, u4: float, lo: float) -> tuple[float, float, float, float]:
    """Clip normalised commands to [lo, 1]; NaN (or anything not comparable) becomes lo."""
    out = []
    for v in (u1, u2, u3, u4):
        v = float(v)
        out.append(1.0 if v > 1.0 else v if v >= lo else lo)  # NaN fails both comparisons
    return out[0], out[1], out[2], out[3]


class Plant:
    """Truth state of one quadrotor: p [m] NED, v [m/s] NED, q_wxyz FRD->NED, w [rad/s] FRD, rotor speeds."""

    __slots__ = (
        "_accel",
        "_cd",
        "_coeffs",
        "_ct",
        "_dist",
        "_ground",
        "_impact",
        "_jtp",
        "_lag_dt",
        "_lag_factor",
        "_lag_gain",
        "_lct",
        "_model",
        "_omax",
        "_omega",
        "_omin",
        "_on_ground",
        "_state",
        "_t",
        "_tau",
        "_u_min",
        "_weight",
        "_wrench",
        "_x",
    )

    def __init__(
        self,
        model: VehicleModel,
        disturbance: Disturbance | None = None,
        *,
        p_ned_m: Vec3 = ZERO3,
        v_ned_m_s: Vec3 = ZERO3,
        q_wxyz: Quat = (1.0, 0.0, 0.0, 0.0),
        w_frd_rad_s: Vec3 = ZERO3,
        omega_rad_s: Sequence[float] | None = None,
        ground: bool = True,
        t_s: float = 0.0,
    ) -> None:
        """Build a plant at rest (by default on the ground at the origin, level, nose North, motors stopped).

        omega_rad_s: initial rotor speeds [rad/s] (e.g. four times model.omega_hover_rad_s); default 0.
        ground: enforce the ground plane D = 0 (off for free-flight tests).
        """
        self._model = model
        self._dist = disturbance
        self._ground = bool(ground)
        self._coeffs = body_coefficients(model)
        self._ct = model.c_thrust_n_s2
        self._lct = model.arm_m * model.c_thrust_n_s2
        self._cd = model.c_drag_nm_s2
        self._jtp = model.rotor_inertia_kg_m2
        self._tau = model.tau_motor_s
        self._omax = model.omega_max_rad_s
        self._omin = model.omega_min_rad_s
        self._weight = model.mass_kg * G_M_S2
        self._u_min = min(self._omin / self._omax, 1.0)  # O_c = u O_max clipped to [omega_min, omega_max]
        self._lag_dt = -1.0
        self._lag_factor = 0.0
        self._lag_gain = 0.0
        self._t = 0.0
        self._x: State = (0.0,) * 13  # type: ignore[assignment]
        self._omega = (0.0, 0.0, 0.0, 0.0)
        self._wrench: Wrench = (0.0, 0.0, 0.0, 0.0)
        self._accel: Vec3 = ZERO3
        self._impact: Vec3 = ZERO3  # velocity NED the ground took away since `imu_specific_force_frd` last read
        self._on_ground = False
        self._state: VehicleState | None = None
        self.set_state(
            p_ned_m=p_ned_m,
            v_ned_m_s=v_ned_m_s,
            q_wxyz=q_wxyz,
            w_frd_rad_s=w_frd_rad_s,
            omega_rad_s=(0.0, 0.0, 0.0, 0.0) if omega_rad_s is None else omega_rad_s,
            t_s=t_s,
        )

    # ------------------------------------------------------------------ hot path
    def step(self, u: Sequence[float], dt_s: float, thrust_override_ned_m_s2: Vec3 | None = None) -> None:
        """Advance by dt_s [s] with rotor commands u (4 values, u_i = O_i,cmd / O_max; clipped to [0, 1], NaN = 0).

        thrust_override_ned_m_s2: if given, the specific thrust vector T [m/s^2] NED that drives translation
        instead of the rotors (v_dot = g e3 - T + f_d/m - (K_d/m)(v - v_wind)); rotation is unchanged.
        """
        u1, u2, u3, u4 = u
        lo = self._u_min
        if not (lo <= u1 <= 1.0 and lo <= u2 <= 1.0 and lo <= u3 <= 1.0 and lo <= u4 <= 1.0):
            u1, u2, u3, u4 = _clip_commands(u1, u2, u3, u4, lo)
        if dt_s != self._lag_dt:
            self._set_lag(dt_s)
        # exact ZOH of the lag: O <- O_c + (O - O_c) e = O e + u O_max (1 - e), with O_c = u O_max
        e = self._lag_factor
        ka = self._lag_gain
        o1, o2, o3, o4 = self._omega
        o1 = o1 * e + u1 * ka
        o2 = o2 * e + u2 * ka
        o3 = o3 * e + u3 * ka
        o4 = o4 * e + u4 * ka
        self._omega = (o1, o2, o3, o4)
        s1, s2, s3, s4 = o1 * o1, o2 * o2, o3 * o3, o4 * o4
        lct = self._lct
        wrench = (self._ct * (s1 + s2 + s3 + s4), lct * (s4 - s2), lct * (s1 - s3), self._cd * (s1 - s2 + s3 - s4))
        self._wrench = wrench
        h = self._jtp * (o2 + o4 - o1 - o3)
        dist = self._dist
        if dist is None:
            x, accel = rk4_step(self._x, wrench, h, self._coeffs, dt_s, ZERO3, ZERO3, ZERO3,
                                thrust_override_ned_m_s2)
        else:
            f, tq, wind = dist.update(self._t)
            x, accel = rk4_step(self._x, wrench, h, self._coeffs, dt_s, f, tq, wind, thrust_override_ned_m_s2)
        self._t += dt_s
        if self._ground and x[2] >= 0.0:
            vn, ve, vd = x[3], x[4], x[5]
            a_free = accel
            x, accel = self._contact(x, accel)
            if x[5] != vd:  # the ground stopped the vehicle: what the reported accel does not account for
                i = self._impact
                self._impact = (i[0] + vn - x[3] - (a_free[0] - accel[0]) * dt_s,
                                i[1] + ve - x[4] - (a_free[1] - accel[1]) * dt_s,
                                i[2] + vd - x[5] - (a_free[2] - accel[2]) * dt_s)
            self._on_ground = True
        else:
            self._on_ground = False
        self._x = x
        self._accel = accel
        self._state = None

    def _set_lag(self, dt_s: float) -> None:
        self._lag_dt = dt_s
        self._lag_factor = math.exp(-dt_s / self._tau) if self._tau > 0.0 else 0.0
        self._lag_gain = self._omax * (1.0 - self._lag_factor)

    def _contact(self, x: State, accel: Vec3) -> tuple[State, Vec3]:
        """Ground plane D = 0 (control.md 1.4): no sinking; touching or resting stops the vehicle level."""
        pn, pe, _, vn, ve, vd, qw, qx, qy, qz, wp, wq, wr = x
        if vd > 0.0:
            psi = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
            x = (pn, pe, 0.0, 0.0, 0.0, 0.0, math.cos(0.5 * psi), 0.0, 0.0, math.sin(0.5 * psi), 0.0, 0.0, 0.0)
            vd = 0.0
        else:
            x = (pn, pe, 0.0, vn, ve, vd, qw, qx, qy, qz, wp, wq, wr)
        if vd >= 0.0 and accel[2] > 0.0:
            accel = ZERO3  # resting: the ground reaction cancels whatever would push the vehicle into it
        return x, accel

    # ------------------------------------------------------------------ teleport / reads
    def set_state(
        self,
        *,
        p_ned_m: Vec3 | None = None,
        v_ned_m_s: Vec3 | None = None,
        q_wxyz: Quat | None = None,
        w_frd_rad_s: Vec3 | None = None,
        omega_rad_s: Sequence[float] | None = None,
        t_s: float | None = None,
    ) -> None:
        """Teleport: replace the given parts of the state (None keeps them); q is normalised, ground applied."""
        x = list(self._x)
        if p_ned_m is not None:
            x[0:3] = (float(v) for v in p_ned_m)
        if v_ned_m_s is not None:
            x[3:6] = (float(v) for v in v_ned_m_s)
        if q_wxyz is not None:
            n = math.sqrt(sum(float(c) * float(c) for c in q_wxyz))
            if not (n > 0.0 and math.isfinite(n)):
                raise ValueError(f"q_wxyz must be a non-zero finite quaternion, got {q_wxyz}")
            x[6:10] = (float(c) / n for c in q_wxyz)
        if w_frd_rad_s is not None:
            x[10:13] = (float(v) for v in w_frd_rad_s)
        if not all(math.isfinite(v) for v in x):
            raise ValueError(f"state must be finite, got {x}")
        if omega_rad_s is not None:
            if len(omega_rad_s) != 4 or not all(math.isfinite(o) and o >= 0.0 for o in omega_rad_s):
                raise ValueError(f"omega_rad_s must be 4 finite speeds >= 0, got {omega_rad_s}")
            o1, o2, o3, o4 = (float(o) for o in omega_rad_s)
            self._omega = (o1, o2, o3, o4)
            s1, s2, s3, s4 = o1 * o1, o2 * o2, o3 * o3, o4 * o4
            self._wrench = (self._ct * (s1 + s2 + s3 + s4), self._lct * (s4 - s2), self._lct * (s1 - s3),
                            self._cd * (s1 - s2 + s3 - s4))
        if t_s is not None:
            self._t = float(t_s)
        state: State = tuple(x)  # type: ignore[assignment]
        o1, o2, o3, o4 = self._omega
        forces = self._dist.update(self._t) if self._dist is not None else (ZERO3, ZERO3, ZERO3)
        d = derivative(state, self._wrench, self._jtp * (o2 + o4 - o1 - o3), self._model, *forces)
        accel: Vec3 = (d[3], d[4], d[5])
        if self._ground and state[2] >= 0.0:
            state, accel = self._contact(state, accel)
            self._on_ground = True
        else:
            self._on_ground = False
        self._x = state
        self._accel = accel
        self._state = None
        log.debug("plant state set: t %.3f s, p %s m", self._t, state[0:3])

    @property
    def model(self) -> VehicleModel:
        return self._model

    @property
    def t_s(self) -> float:
        """Sim time [s]."""
        return self._t

    @property
    def raw_state(self) -> State:
        """The raw state tuple (p NED, v NED, q_wxyz, w FRD), see sim.plant.dynamics."""
        return self._x

    @property
    def rotor_speeds_rad_s(self) -> tuple[float, float, float, float]:
        """Rotor speeds O_1..O_4 [rad/s] (front, right, rear, left)."""
        return self._omega

    @property
    def wrench(self) -> Wrench:
        """Last U1 [N], U2..U4 [N m] FRD from the forward mixer."""
        return self._wrench

    @property
    def accel_ned_m_s2(self) -> Vec3:
        """v_dot [m/s^2] NED at the current state (the last derivative; zero while resting on the ground)."""
        return self._accel

    @property
    def on_ground(self) -> bool:
        """Touching the ground plane D = 0."""
        return self._on_ground

    @property
    def landed(self) -> bool:
        """On the ground with collective thrust below weight."""
        return self._on_ground and self._wrench[0] < self._weight

    def state(self) -> VehicleState:
        """Truth state as the FC's VehicleState (built once per step, however often it is asked for)."""
        s = self._state
        if s is None:
            x = self._x
            s = self._state = VehicleState(
                self._t, (x[0], x[1], x[2]), (x[3], x[4], x[5]), (x[6], x[7], x[8], x[9]), (x[10], x[11], x[12]),
                self._on_ground and self._wrench[0] < self._weight,
            )
        return s

    def imu_specific_force_frd(self, period_s: float) -> Vec3:
        """What an accelerometer sampled every `period_s` [s] reads: `specific_force_frd`, plus the touchdowns since
        the last read as their mean deceleration over the period (the contact stops the vehicle within one plant
        step, which the last step's derivative does not show; without it the IMU's velocity would go on into
        the ground). Call once per sample."""
        f = self.specific_force_frd()
        dn, de, dd = self._impact
        if dn == 0.0 and de == 0.0 and dd == 0.0:
            return f
        self._impact = ZERO3
        _, _, _, _, _, _, w, x, y, z, _, _, _ = self._x
        k = -1.0 / period_s  # the velocity taken away, as an acceleration over the period
        an, ae, ad = dn * k, de * k, dd * k
        return (
            f[0] + (1.0 - 2.0 * (y * y + z * z)) * an + 2.0 * (x * y + w * z) * ae + 2.0 * (x * z - w * y) * ad,
            f[1] + 2.0 * (x * y - w * z) * an + (1.0 - 2.0 * (x * x + z * z)) * ae + 2.0 * (y * z + w * x) * ad,
            f[2] + 2.0 * (x * z + w * y) * an + 2.0 * (y * z - w * x) * ae + (1.0 - 2.0 * (x * x + y * y)) * ad,
        )

    def euler(self) -> Vec3:
        """(roll, pitch, yaw) [rad], ZYX, for logs."""
        x = self._x
        return euler_from_quat((x[6], x[7], x[8], x[9]))

    def specific_force_frd(self) -> Vec3:
        """Accelerometer truth f_B = R^T (v_dot - g e3) [m/s^2] FRD: (0, 0, -g) in hover and at rest, 0 in free fall."""
        _, _, _, _, _, _, w, x, y, z, _, _, _ = self._x
        an, ae, ad = self._accel
        ad -= G_M_S2
        # columns of R(q) (rows of R^T), as fc.contracts.geometry.rot_matrix
        return (
            (1.0 - 2.0 * (y * y + z * z)) * an + 2.0 * (x * y + w * z) * ae + 2.0 * (x * z - w * y) * ad,
            2.0 * (x * y - w * z) * an + (1.0 - 2.0 * (x * x + z * z)) * ae + 2.0 * (y * z + w * x) * ad,
            2.0 * (x * z + w * y) * an + 2.0 * (y * z - w * x) * ae + (1.0 - 2.0 * (x * x + y * y)) * ad,
        )
