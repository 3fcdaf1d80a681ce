"""The flight controller's typed configuration tree, from fc/config/default.yaml plus overrides, strict. Pure.

`fc/config/default.yaml` is the single source of the default values; a user file (or a dict of overrides) is
deep-merged on top and the result goes through `fc.contracts.schema.from_dict`, so an unknown key or a bad value is
an error naming the key. Only composition roots call `load_config`; everything else receives `FcConfig`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from fc.avoidance.apf import ApfConfig
from fc.contracts.schema import ConfigError, deep_merge, from_dict, num, read_yaml
from fc.contracts.types import Axis, VehicleModel
from fc.control.refgen import RefGenConfig
from fc.control.smc import SmcGains, Surface

DEFAULT_CONFIG_PATH = Path(__file__).with_name("default.yaml")
ControllerName = Literal["st_smc", "nt_st_smc"]
InnerLoop = Literal["physical", "ideal"]


@dataclass(frozen=True, slots=True)
class AxisGains:
    """One channel's row of Table 2 / Table 4: k1 = k2 = k and the surface slope lam."""

    k: float = num(lo=0.0, lo_open=True, doc="reaching and integral gain (k1 = k2 = k)")
    lam: float = num(lo=0.0, lo_open=True, unit="1/s", doc="surface slope")


@dataclass(frozen=True, slots=True)
class GainTable:
    """A controller's gains for the six channels (x North, y East, z Down, roll, pitch, yaw)."""

    x: AxisGains
    y: AxisGains
    z: AxisGains
    roll: AxisGains
    pitch: AxisGains
    yaw: AxisGains
    delta: float = num(lo=0.0, lo_open=True, doc="smoothing width of the integral sign")
    gamma: float = num(4.0 / 3.0, lo=1.0, lo_open=True, hi=2.0, doc="NT exponent p/q (ST ignores it)")

    def row(self, axis: Axis) -> AxisGains:
        return (self.x, self.y, self.z, self.roll, self.pitch, self.yaw)[axis]


@dataclass(frozen=True, slots=True)
class AxisRules:
    """Discrete-time rules shared by a loop's channels (control.md 2.1 D4, D5; 2.5 w_max)."""

    rho: float = num(lo=0.0, lo_open=True, hi=1.0, doc="reaching exponent")
    s_lin: float = num(lo=0.0, doc="D4 linear patch below |s| < s_lin")
    eps: float = num(lo=0.0, doc="D5 NT linear damping below |e_dot| < eps")
    w_max: float = num(lo=0.0, lo_open=True, doc="integral clamp [m/s^2 or rad/s^2]")


@dataclass(frozen=True, slots=True)
class InnerLoopConfig:
    """What changes between the physical cascade and the paper's ideal inner loop (control.md 2.7)."""

    c_pos: float = num(lo=0.0, lo_open=True, hi=1.0, doc="scale on the position k")
    filter_a_max_rad_s2: float = num(lo=0.0, lo_open=True, unit="rad/s^2", doc="command filter accel limit")


@dataclass(frozen=True, slots=True)
class CommandFilterConfig:
    """Second-order attitude-reference filter (control.md 2.5)."""

    wn_rad_s: float = num(lo=0.0, lo_open=True, unit="rad/s")
    zeta: float = num(lo=0.0, lo_open=True, hi=5.0)


@dataclass(frozen=True, slots=True)
class PositionLoopConfig:
    """Thrust-vector inversion limits (control.md 2.4)."""

    tilt_max_deg: float = num(lo=1.0, hi=80.0, unit="deg")
    f_down_min_g: float = num(lo=0.0, lo_open=True, hi=1.0, doc="minimum vertical specific thrust / g")
    u1_max_frac: float = num(lo=0.0, lo_open=True, hi=1.0, doc="U1 limit as a fraction of 4 c_T O_max^2")
    cos_tilt_min: float = num(lo=0.05, hi=1.0, doc="floor on cos(phi) cos(theta) in the z law")


@dataclass(frozen=True, slots=True)
class NavConfig:
    """Mode behaviour (PX4 parameter names in brackets)."""

    takeoff_alt_m: float = num(lo=0.5, hi=500.0, unit="m", doc="default takeoff height above home [MIS_TAKEOFF_ALT]")
    takeoff_tol_m: float = num(lo=0.01, hi=5.0, unit="m", doc="takeoff is complete within this height error")
    land_speed_m_s: float = num(lo=0.1, hi=5.0, unit="m/s", doc="final descent speed [MPC_LAND_SPEED]")
    rtl_alt_m: float = num(lo=0.0, hi=500.0, unit="m", doc="minimum return height above home [RTL_RETURN_ALT]")
    k_goto_1_s: float = num(lo=0.05, hi=5.0, unit="1/s", doc="attraction gain outside follow-target [MPC_XY_P]")
    acceptance_radius_m: float = num(lo=0.05, hi=50.0, unit="m", doc="waypoint / home reached [NAV_ACC_RAD]")
    idle_throttle: float = num(lo=0.0, hi=0.5, doc="rotor command while armed on the ground [MPC_THR_MIN]")
    disarm_land_s: float = num(lo=0.0, hi=60.0, unit="s", doc="auto-disarm after touchdown [COM_DISARM_LAND]")
    disarm_preflight_s: float = num(lo=0.0, hi=600.0, unit="s", doc="auto-disarm if no takeoff [COM_DISARM_PRFLT]")
    land_detect_s: float = num(lo=0.05, hi=10.0, unit="s", doc="touchdown must persist this long")
    max_tilt_arm_deg: float = num(lo=1.0, hi=90.0, unit="deg", doc="pre-arm check: attitude within this tilt")
    state_timeout_s: float = num(lo=0.001, hi=10.0, unit="s", doc="a state older than this is stale")


OffboardLossAction = Literal["hold", "land", "rtl"]
GcsLossAction = Literal["off", "hold", "rtl", "land"]


@dataclass(frozen=True, slots=True)
class FailsafeConfig:
    """Link-loss failsafes (PX4 parameter names in brackets; the GCS-loss failsafe is on by default, unlike PX4)."""

    offboard_loss_s: float = num(1.0, lo=0.0, hi=60.0, unit="s",
                                 doc="offboard setpoint stream lost after this long [COM_OF_LOSS_T]")
    offboard_loss_action: OffboardLossAction = "hold"  # [COM_OBL_RC_ACT]
    gcs_loss_s: float = num(10.0, lo=5.0, hi=300.0, unit="s",
                            doc="no MAVLink from the GCS for this long [COM_DL_LOSS_T]")
    gcs_loss_action: GcsLossAction = "hold"  # [NAV_DLL_ACT] (PX4 default: off)
    target_loss_s: float = num(1.0, lo=0.1, hi=60.0, unit="s", doc="follow-target stream stale after this long")
    action_delay_s: float = num(5.0, lo=0.0, hi=25.0, unit="s",
                                doc="hold this long before the failsafe action [COM_FAIL_ACT_T]")


@dataclass(frozen=True, slots=True)
class Gains:
    """Table 2 (ST-SMC) and Table 4 (NT-ST-SMC)."""

    st_smc: GainTable
    nt_st_smc: GainTable


@dataclass(frozen=True, slots=True)
class FcConfig:
    """The whole flight-controller configuration."""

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
    nav: NavConfig
    apf: ApfConfig = ApfConfig()
    refgen: RefGenConfig = RefGenConfig()
    failsafe: FailsafeConfig = FailsafeConfig()

    @property
    def control_dt_s(self) -> float:
        return 1.0 / self.control_rate_hz

    @property
    def loop(self) -> InnerLoopConfig:
        """The inner-loop settings in force."""
        return self.ideal if self.inner_loop == "ideal" else self.physical

    def axis_gains(self, axis: Axis) -> SmcGains:
        """The SmcGains of one channel for the configured controller and inner loop."""
        table: GainTable = getattr(self.gains, self.controller)
        row = table.row(axis)
        position = axis <= Axis.Z
        rules = self.position_rules if position else self.attitude_rules
        k = row.k * (self.loop.c_pos if position else 1.0)
        return SmcGains(
            surface=Surface(self.controller), lam=row.lam, k1=k, k2=k, rho=rules.rho, delta=table.delta,
            gamma=table.gamma, w_max=rules.w_max, s_lin=rules.s_lin, eps=rules.eps,
        )


def load_config(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> FcConfig:
    """fc/config/default.yaml, then the file at `path`, then `overrides`, merged and checked strictly."""
    data = read_yaml(DEFAULT_CONFIG_PATH)
    source = str(DEFAULT_CONFIG_PATH)
    if path is not None:
        user = read_yaml(path)
        if user is not None and not isinstance(user, Mapping):
            raise ConfigError(f"{path}: must be a mapping")
        data = deep_merge(data, user or {})
        source = str(path)
    if overrides:
        data = deep_merge(data, overrides)
    return from_dict(FcConfig, data, source=source)
