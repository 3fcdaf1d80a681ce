"""Typed messages between the flight controller, the plant and the ground side (our `msg/`). Pure.

Per-step messages are NamedTuples (immutable and cheap to build: this is the 500 Hz hot path);
configuration-like types are frozen dataclasses. Frames are in the field names: world NED (x North,
y East, z Down), body FRD, as MAVLink. Quaternions are Hamilton, scalar first (`q_wxyz`), rotating FRD
components into NED, the convention of HIL_STATE_QUATERNION.attitude_quaternion and ATTITUDE_QUATERNION.
`sim` and `gcs` import from `fc` only this module and the other shared ones (schema, geometry, hil_codec).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple, TypeVar

from fc.contracts.schema import num

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
ZERO3: Vec3 = (0.0, 0.0, 0.0)
T = TypeVar("T")

# `@mypyc_attr(native_class=False)` keeps a config dataclass of a compiled module a Python class
# (fc.platform.accel). mypyc reads it; at run time it is an identity, and mypy_extensions comes with mypy,
# which only the build has: without it, this one.
try:
    from mypy_extensions import mypyc_attr
except ImportError:
    def mypyc_attr(*attrs: str, **kwattrs: object) -> Callable[[T], T]:  # type: ignore[misc]
        return lambda cls: cls


# `fast_tuple(Cls, (v1, ..., vn))` is `Cls(v1, ..., vn)` for a NamedTuple, without the namedtuple's
# Python-level __new__ (which costs as much as making the tuple): for the per-step hot paths only. It
# takes every field in order (no defaults, no arity check).
fast_tuple = tuple.__new__


class VehicleState(NamedTuple):
    """Vehicle state as the FC sees it (truth today; an estimator later)."""

    t_s: float  # sim time of the sample [s]
    p_ned_m: Vec3  # position [m], NED
    v_ned_m_s: Vec3  # velocity [m/s], NED
    q_wxyz: Quat  # attitude, FRD -> NED
    w_frd_rad_s: Vec3  # body rates [rad/s], FRD
    landed: bool = False  # resting on the ground


class Reference(NamedTuple):
    """What the cascade tracks: a NED position reference with feed-forward, and yaw.

    With `roll_pitch_rad` set, the horizontal position channels are off and roll and pitch track the
    given angles instead (through the command filter); altitude stays on the z law (scenario S1).
    """

    p_ned_m: Vec3
    v_ned_m_s: Vec3 = ZERO3
    a_ned_m_s2: Vec3 = ZERO3
    yaw_rad: float = 0.0
    roll_pitch_rad: tuple[float, float] | None = None


class ActuatorCommand(NamedTuple):
    """Normalised rotor commands u_i = Omega_i,cmd / Omega_max in [0, 1], rotors 1..4 ('+': F, R, B, L)."""

    t_s: float
    motors: tuple[float, float, float, float]
    armed: bool = True


class AxisStatus(NamedTuple):
    """One sliding-mode channel after a step: error, error rate, surface, integral term, command."""

    e: float
    e_dot: float
    s: float
    w: float
    a_cmd: float


class Axis(enum.IntEnum):
    """The six SMC channels, in the order of every per-channel tuple."""

    X = 0
    Y = 1
    Z = 2
    ROLL = 3
    PITCH = 4
    YAW = 5


class ControlStatus(NamedTuple):
    """Diagnostics of one control step (PX4's rate_ctrl_status, simple-pid's components)."""

    s: tuple[float, float, float, float, float, float]  # sliding variables x, y, z, roll, pitch, yaw
    u: tuple[float, float, float, float]  # U1 [N], U2..U4 [N m] after the mixer's saturation handling
    eta_d_rad: Vec3  # filtered attitude reference roll, pitch, yaw [rad]
    eta_cmd_rad: Vec3  # raw attitude command of the position loop (before the filter) [rad]
    thrust_ned_m_s2: Vec3  # commanded specific thrust vector (U1/m) f/|f|, NED [m/s^2]
    saturated: bool  # the mixer had to reshape the command


class StepOutput(NamedTuple):
    """Everything one FC step produces."""

    actuators: ActuatorCommand
    status: ControlStatus


@dataclass(frozen=True, slots=True)
class Obstacle:
    """A sphere in the world (also used for the target, with radius 0)."""

    id: str
    p_ned_m: Vec3
    v_ned_m_s: Vec3 = ZERO3
    radius_m: float = 0.0


@dataclass(frozen=True, slots=True)
class WorldSnapshot:
    """Target and obstacles at time t_s (the mission clock of whoever produced it)."""

    t_s: float
    target: Obstacle | None = None
    obstacles: tuple[Obstacle, ...] = field(default_factory=tuple)


G_M_S2 = 9.81  # gravity [m/s^2], +D


@dataclass(frozen=True, slots=True)
class VehicleModel:
    """Rigid-body and rotor parameters of a '+' quadrotor (control.md 1.2-1.4).

    The plant is built from one (sim/profiles/*.yaml) and the FC's model-based laws use one (fc config
    `model:`); by default they are the same profile.
    """

    mass_kg: float = num(lo=0.0, lo_open=True, hi=1000.0, unit="kg")
    inertia_kg_m2: Vec3 = num(lo=0.0, lo_open=True, hi=100.0, unit="kg m^2", doc="Ixx, Iyy, Izz (FRD)")
    arm_m: float = num(lo=0.0, lo_open=True, hi=10.0, unit="m", doc="rotor distance from the centre")
    c_thrust_n_s2: float = num(lo=0.0, lo_open=True, hi=1.0, unit="N s^2", doc="thrust = c_T Omega^2")
    c_drag_nm_s2: float = num(lo=0.0, lo_open=True, hi=1.0, unit="N m s^2", doc="drag moment = c_d Omega^2")
    rotor_inertia_kg_m2: float = num(6e-5, lo=0.0, hi=1.0, unit="kg m^2", doc="J_tp")
    tau_motor_s: float = num(0.03, lo=0.0, hi=1.0, unit="s", doc="first-order motor lag")
    thrust_to_weight: float = num(2.0, lo=1.0, lo_open=True, hi=10.0, doc="sets Omega_max")
    omega_min_rad_s: float = num(0.0, lo=0.0, hi=10_000.0, unit="rad/s")
    drag_n_s_m: float = num(0.0, lo=0.0, hi=100.0, unit="N s/m", doc="linear translational drag (wind acts through it)")
    radius_m: float = num(0.4, lo=0.0, hi=10.0, unit="m", doc="collision radius")

    @property
    def omega_hover_rad_s(self) -> float:
        return math.sqrt(self.mass_kg * G_M_S2 / (4.0 * self.c_thrust_n_s2))

    @property
    def omega_max_rad_s(self) -> float:
        return math.sqrt(self.thrust_to_weight) * self.omega_hover_rad_s

    @property
    def u1_max_n(self) -> float:
        return 4.0 * self.c_thrust_n_s2 * self.omega_max_rad_s**2


class OffboardSetpoint(NamedTuple):
    """One SET_POSITION_TARGET_LOCAL_NED, validated: the fields in use (None = not controlled), NED."""

    p_ned_m: Vec3 | None = None
    v_ned_m_s: Vec3 | None = None
    a_ned_m_s2: Vec3 | None = None
    yaw_rad: float | None = None
    yaw_rate_rad_s: float | None = None


# HIL_SENSOR's decoded fields, in pymavlink's fieldnames order (fc.contracts.hil_codec): time_usec, xacc, yacc,
# zacc [m/s^2], xgyro, ygyro, zgyro [rad/s], xmag, ymag, zmag [G], abs_pressure, diff_pressure [hPa],
# pressure_alt [m], temperature [degC], fields_updated, id
SensorFields = tuple[int, float, float, float, float, float, float, float, float, float, float, float, float, float,
                     int, int]


class LatestSensor:
    """The latest HIL_SENSOR (id 0) the fc took, as decoded: the loop writes it each control period (one
    assignment), telemetry reads it (HIGHRES_IMU, SCALED_PRESSURE). None until the first one."""

    __slots__ = ("fields",)

    def __init__(self) -> None:
        self.fields: SensorFields | None = None
