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
from fc.contracts.names import EstimatorName
from fc.contracts.schema import ConfigError, deep_merge, from_dict, num, read_yaml
from fc.control.config import ControlConfig
from fc.control.refgen import RefGenConfig
from fc.estimation.config import EkfConfig

DEFAULT_CONFIG_PATH = Path(__file__).with_name("default.yaml")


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
    pos_fs_eph_m: float = num(5.0, lo=-1.0, hi=400.0, unit="m",
                              doc="horizontal position accuracy for a valid estimate (lost at 2.5 times it; "
                                  "< 0: the estimator's flags alone) [COM_POS_FS_EPH]")


LinkAccept = Literal["drop", "accept"]
SigningPolicy = Literal["auto", "required", "off"]
SigningSetupLink = Literal["off", "gcs", "api"]


@dataclass(frozen=True, slots=True)
class LinkConfig:
    """Who may talk to the fc on its MAVLink links (PX4 / ArduPilot parameter names in brackets)."""

    gcs_sysid: float = num(255.0, lo=1.0, hi=255.0,
                           doc="system id of the configured ground station; only its heartbeats feed the "
                               "GCS-loss failsafe and only it may move a pinned link [MAV_GCS_SYSID]")
    api_sysid: float = num(245.0, lo=1.0, hi=255.0,
                           doc="system id of the configured API client on the API link (MAVSDK's default "
                               "ground station is 245); counts as a ground station there")
    # frame policy and signing: read when the links are built (fixed at start)
    mavlink1: LinkAccept = "drop"  # MAVLink 1 frames; never accepted on a signed-only link [MAV_PROTO_V1]
    unknown_msgs: LinkAccept = "drop"  # message ids outside our dialect (their CRC cannot be checked) [MAV_UNKNOWN_MSG]
    gcs_signing: SigningPolicy = "auto"  # GCS link: auto = signed-only once a key exists [MAV_GCS_SIGN]
    api_signing: SigningPolicy = "off"  # API link: off = unsigned (MAVSDK cannot sign), loopback only [MAV_API_SIGN]
    signing_setup: SigningSetupLink = "gcs"  # the link SETUP_SIGNING may come on, from 127.0.0.1 [MAV_SIGN_SETUP]


FenceAction = Literal["none", "warn", "hold", "rtl", "land"]


@dataclass(frozen=True, slots=True)
class FenceConfig:
    """The geofence about home (PX4 parameter names in brackets; every limit 0 = off, as PX4's defaults)."""

    action: FenceAction = "hold"  # [GF_ACTION] (PX4 numbering; Terminate is refused, as PX4 without CBRK_FLIGHTTERM)
    max_hor_dist_m: float = num(0.0, lo=0.0, hi=10_000.0, unit="m",
                                doc="maximum horizontal distance from home, 0 = off [GF_MAX_HOR_DIST]")
    max_ver_dist_m: float = num(0.0, lo=0.0, hi=1_000.0, unit="m",
                                doc="maximum height above home, 0 = off [GF_MAX_VER_DIST]")
    box_n_min_m: float = num(0.0, lo=-10_000.0, hi=0.0, unit="m", doc="fence box about home: North minimum")
    box_n_max_m: float = num(0.0, lo=0.0, hi=10_000.0, unit="m", doc="fence box about home: North maximum")
    box_e_min_m: float = num(0.0, lo=-10_000.0, hi=0.0, unit="m", doc="fence box about home: East minimum")
    box_e_max_m: float = num(0.0, lo=0.0, hi=10_000.0, unit="m", doc="fence box about home: East maximum")
    box_d_min_m: float = num(0.0, lo=-1_000.0, hi=0.0, unit="m",
                             doc="fence box about home: Down minimum (minus the box's height above home)")
    box_d_max_m: float = num(0.0, lo=0.0, hi=1_000.0, unit="m", doc="fence box about home: Down maximum")
    margin_m: float = num(1.0, lo=0.0, hi=100.0, unit="m",
                          doc="a breach holds, and a follow goal stops, this far inside the fence")


FollowAltMode = Literal["2d", "terrain", "3d"]  # FLW_TGT_ALT_M 0, 1, 2 (PX4's values)


@dataclass(frozen=True, slots=True)
class FollowConfig:
    """Follow-target's offset from a MAVLink target and its estimate filter (PX4's names in brackets)."""

    distance_m: float = num(8.0, lo=1.0, hi=1000.0, unit="m",
                            doc="horizontal distance from the target [FLW_TGT_DST]")
    height_m: float = num(8.0, lo=8.0, hi=500.0, unit="m",
                          doc="height above home (2D, terrain) or above the target (3D) [FLW_TGT_HT]")
    angle_deg: float = num(180.0, lo=-180.0, hi=180.0, unit="deg",
                           doc="follow angle from the target's course, clockwise: 0 in front, 90 right, "
                               "180 behind [FLW_TGT_FA]")
    responsiveness: float = num(0.1, lo=0.0, hi=1.0, unit="s",
                                doc="target estimate filter time constant; lower is more responsive, "
                                    "0 takes each sample as it is [FLW_TGT_RS]")
    alt_mode: FollowAltMode = "2d"  # [FLW_TGT_ALT_M]: 2d (height above home), terrain (= home here), 3d (target)
    max_vel_m_s: float = num(5.0, lo=0.0, hi=20.0, unit="m/s",
                             doc="maximum tangential speed around the target while the orbit angle turns to "
                                 "the follow angle [FLW_TGT_MAX_VEL]")


@dataclass(frozen=True, slots=True)
class FcConfig(ControlConfig):
    """The whole flight-controller configuration: the laws' settings and the rest."""

    nav: NavConfig
    apf: ApfConfig = ApfConfig()
    refgen: RefGenConfig = RefGenConfig()
    failsafe: FailsafeConfig = FailsafeConfig()
    link: LinkConfig = LinkConfig()
    fence: FenceConfig = FenceConfig()
    follow: FollowConfig = FollowConfig()
    estimator: EstimatorName = "ekf"  # what the fc flies on: the onboard EKF or the sim's truth [EKF2_EN]
    ekf: EkfConfig = EkfConfig()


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
