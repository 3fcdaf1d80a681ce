"""Cascade: the fixed-rate control laws, state + reference -> rotor commands. Pure.

The FlightController runs one every control period (in the fc process and in the in-process simulator);
the paper-comparison scenarios drive it directly with their references. One step (control.md 2.4):
position loop -> command filter on (phi_d, theta_d), yaw filter on psi_d -> attitude loop -> inverse mixer
-> u_i = O_i / O_max.
The mixer's saturation flag is fed back as `limit` to every axis on the next
step, and the rotor momentum h of the gyro term comes from the last commanded speeds. On the ground
(`ground`: a takeoff not yet detected) the position loop limits the tilt to GROUND_TILT_MAX_DEG, and a
step that meets that limit counts as saturated for the attitude laws too: the ground holds the vehicle level,
so no integral term may grow on an attitude error the vehicle cannot follow (PX4 stops its integrators while
landed or maybe landed).
"""

from __future__ import annotations

import math

from fc.contracts.geometry import euler_from_quat, euler_rates
from fc.contracts.types import ActuatorCommand, ControlStatus, Reference, StepOutput, VehicleState, fast_tuple
from fc.control.attitude import (
    YAW_ACCEL_MAX_RAD_S2,
    YAW_LEASH_RAD,
    YAW_RATE_MAX_RAD_S,
    YAW_WN_RAD_S,
    AttitudeController,
    CommandFilter,
    YawFilter,
)
from fc.control.config import ControlConfig
from fc.control.mixer import Mixer
from fc.control.position import PositionController

_ZERO4 = (0.0, 0.0, 0.0, 0.0)


class Cascade:
    """Position and attitude ST-SMC / NT-ST-SMC laws, command filter and mixer of one quadrotor."""

    __slots__ = ("_fresh", "_h", "_jtp", "_limit", "att", "cfg", "last_status", "mixer", "pitch_ref", "pos",
                 "roll_ref", "yaw_ref")

    def __init__(self, cfg: ControlConfig):
        self.cfg = cfg
        self.pos = PositionController(cfg)
        self.att = AttitudeController(cfg)
        self.mixer = Mixer(cfg.model)
        dt = cfg.control_dt_s
        fc = cfg.command_filter
        a_max = cfg.loop.filter_a_max_rad_s2
        self.roll_ref = CommandFilter(fc.wn_rad_s, fc.zeta, a_max, dt)
        self.pitch_ref = CommandFilter(fc.wn_rad_s, fc.zeta, a_max, dt)
        self.yaw_ref = YawFilter(YAW_WN_RAD_S, YAW_ACCEL_MAX_RAD_S2, YAW_RATE_MAX_RAD_S, YAW_LEASH_RAD, dt)
        self._jtp = cfg.model.rotor_inertia_kg_m2
        self._h = 0.0
        self._limit = False
        self._fresh = True
        self.last_status: ControlStatus | None = None

    def reset(self) -> None:
        """Forget integral and filter state; the next step starts the filters at the measured attitude."""
        self.pos.reset()
        self.att.reset()
        self._h = 0.0
        self._limit = False
        self._fresh = True

    def carry_over(self, old: Cascade) -> None:
        """Take the non-gain state of another cascade (used when the gains change in flight)."""
        self._h, self._limit, self._fresh = old._h, old._limit, old._fresh
        y, yo = self.yaw_ref, old.yaw_ref
        y.x, y.x_dot, y.x_ddot = yo.x, yo.x_dot, yo.x_ddot
        self.last_status = old.last_status

    def step(self, state: VehicleState, ref: Reference, armed: bool = True, ground: bool = False) -> StepOutput:
        """One control period. Disarmed: all motors 0 and the laws are held at reset. `ground`: still on the
        ground (the tilt limited to GROUND_TILT_MAX_DEG, meeting it held as a saturation)."""
        if not armed:
            self.reset()
            return StepOutput(ActuatorCommand(state.t_s, _ZERO4, False), self._idle_status())
        phi, theta, psi = euler_from_quat(state.q_wxyz)
        eta_dot = euler_rates(phi, theta, state.w_frd_rad_s)
        if self._fresh:
            self.roll_ref.reset(phi)
            self.pitch_ref.reset(theta)
            self.yaw_ref.reset(ref.yaw_rad)
            self._fresh = False
        limit = self._limit
        pos = self.pos
        phi_d, theta_d, u1, thrust = pos.update(
            state.p_ned_m, state.v_ned_m_s, ref, psi, math.cos(phi) * math.cos(theta), limit, ground
        )
        self.roll_ref.update(phi_d)
        self.pitch_ref.update(theta_d)
        yaw_ref = self.yaw_ref
        yaw_ref.update(ref.yaw_rad, psi)
        u2, u3, u4 = self.att.update((phi, theta, psi), eta_dot, self.roll_ref, self.pitch_ref, yaw_ref, self._h,
                                   limit or pos.ground_limited)
        mix = self.mixer.mix(u1, u2, u3, u4)
        o = mix.omega_rad_s
        self._h = self._jtp * (-o[0] + o[1] - o[2] + o[3])
        self._limit = mix.saturated
        att = self.att
        status = fast_tuple(ControlStatus, (
            (pos.x.s, pos.y.s, pos.z.s, att.roll.s, att.pitch.s, att.yaw.s),
            mix.wrench,
            (self.roll_ref.x, self.pitch_ref.x, yaw_ref.x),
            (phi_d, theta_d, ref.yaw_rad),
            thrust,
            mix.saturated,
        ))
        self.last_status = status
        return fast_tuple(StepOutput, (fast_tuple(ActuatorCommand, (state.t_s, mix.u, True)), status))

    def _idle_status(self) -> ControlStatus:
        z = (0.0, 0.0, 0.0)
        return ControlStatus((0.0,) * 6, _ZERO4, z, z, z, False)
