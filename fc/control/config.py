"""The control laws' configuration: gain tables, discrete-time rules, inner-loop and filter settings. Pure.

`ControlConfig` is what the laws read; `fc.config.tree.FcConfig` extends it with the rest of the fc's settings
(one YAML tree, fc/config/default.yaml).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from fc.contracts.names import ControllerName
from fc.contracts.schema import num
from fc.contracts.types import Axis, VehicleModel
from fc.control.smc import SmcGains, Surface

InnerLoop = Literal["physical", "ideal"]


@dataclass(frozen=True, slots=True)
class AxisGains:
    """One channel's row of Table 2 / Table 4: k1 = k2 = k and the surface slope lam."""

    k: float = num(lo=0.0, lo_open=True, hi=1000.0, doc="reaching and integral gain (k1 = k2 = k)")
    lam: float = num(lo=0.0, lo_open=True, hi=100.0, unit="1/s", doc="surface slope")


@dataclass(frozen=True, slots=True)
class GainTable:
    """A controller's gains for the six channels (x North, y East, z Down, roll, pitch, yaw)."""

    x: AxisGains
    y: AxisGains
    z: AxisGains
    roll: AxisGains
    pitch: AxisGains
    yaw: AxisGains
    delta: float = num(lo=0.0, lo_open=True, hi=10.0, doc="smoothing width of the integral sign")
    gamma: float = num(4.0 / 3.0, lo=1.0, lo_open=True, hi=2.0, doc="NT exponent p/q (ST ignores it)")

    def row(self, axis: Axis) -> AxisGains:
        return (self.x, self.y, self.z, self.roll, self.pitch, self.yaw)[axis]


@dataclass(frozen=True, slots=True)
class AxisRules:
    """Discrete-time rules shared by a loop's channels (control.md 2.1 D4, D5; 2.5 w_max)."""

    rho: float = num(lo=0.0, lo_open=True, hi=1.0, doc="reaching exponent")
    s_lin: float = num(lo=0.0, hi=10.0, doc="D4 linear patch below |s| < s_lin")
    eps: float = num(lo=0.0, hi=10.0, doc="D5 NT linear damping below |e_dot| < eps")
    w_max: float = num(lo=0.0, lo_open=True, hi=100.0, doc="integral clamp [m/s^2 or rad/s^2]")


@dataclass(frozen=True, slots=True)
class InnerLoopConfig:
    """What changes between the physical cascade and the paper's ideal inner loop (control.md 2.7)."""

    c_pos: float = num(lo=0.0, lo_open=True, hi=1.0, doc="scale on the position k")
    filter_a_max_rad_s2: float = num(lo=0.0, lo_open=True, hi=1000.0, unit="rad/s^2",
                                     doc="command filter accel limit")


@dataclass(frozen=True, slots=True)
class CommandFilterConfig:
    """Second-order attitude-reference filter (control.md 2.5)."""

    wn_rad_s: float = num(lo=0.0, lo_open=True, hi=200.0, unit="rad/s")
    zeta: float = num(lo=0.0, lo_open=True, hi=5.0)


@dataclass(frozen=True, slots=True)
class PositionLoopConfig:
    """Thrust-vector inversion limits (control.md 2.4)."""

    tilt_max_deg: float = num(lo=1.0, hi=80.0, unit="deg")
    f_down_min_g: float = num(lo=0.0, lo_open=True, hi=1.0, doc="minimum vertical specific thrust / g")
    u1_max_frac: float = num(lo=0.0, lo_open=True, hi=1.0, doc="U1 limit as a fraction of 4 c_T O_max^2")
    cos_tilt_min: float = num(lo=0.05, hi=1.0, doc="floor on cos(phi) cos(theta) in the z law")


@dataclass(frozen=True, slots=True)
class Gains:
    """Table 2 (ST-SMC) and Table 4 (NT-ST-SMC)."""

    st_smc: GainTable
    nt_st_smc: GainTable

    def table(self, controller: ControllerName) -> GainTable:
        """The gain table of one controller."""
        return {"st_smc": self.st_smc, "nt_st_smc": self.nt_st_smc}[controller]


@dataclass(frozen=True, slots=True)
class ControlConfig:
    """What the control laws read: the controller, the rate, the vehicle model and the loops' settings."""

    controller: ControllerName
    inner_loop: InnerLoop
    control_rate_hz: float = num(lo=10.0, hi=4000.0, unit="Hz")
    model: VehicleModel
    gains: Gains
    position_rules: AxisRules
    attitude_rules: AxisRules
    physical: InnerLoopConfig
    ideal: InnerLoopConfig
    command_filter: CommandFilterConfig
    position: PositionLoopConfig

    @property
    def control_dt_s(self) -> float:
        return 1.0 / self.control_rate_hz

    @property
    def loop(self) -> InnerLoopConfig:
        """The inner-loop settings in force."""
        return self.ideal if self.inner_loop == "ideal" else self.physical

    def axis_gains(self, axis: Axis) -> SmcGains:
        """The SmcGains of one channel for the configured controller and inner loop."""
        table = self.gains.table(self.controller)
        row = table.row(axis)
        position = axis <= Axis.Z
        rules = self.position_rules if position else self.attitude_rules
        k = row.k * (self.loop.c_pos if position else 1.0)
        return SmcGains(
            surface=Surface(self.controller), lam=row.lam, k1=k, k2=k, rho=rules.rho, delta=table.delta,
            gamma=table.gamma, w_max=rules.w_max, s_lin=rules.s_lin, eps=rules.eps,
        )
