"""MAVLink parameters over the FcConfig tree: PX4-style names, checked sets, bytewise encoding. Pure.

`PARAMS` names every live-tunable leaf of `FcConfig` (plus read-only views of the few that are fixed at
start). A spec holds only the name, the dotted config path, the kind and the words; the range and unit are
read from the dataclass field's `num()` metadata, so they are never typed twice.

`ParamStore` owns the current config. `set` rewrites the frozen tree along the path with
`dataclasses.replace`, re-validates the whole tree through `fc.contracts.schema.from_dict` (every range and every
`validate()` cross-check) and then the cross-parameter rules in `RULES`; it returns the new config or raises
`ParamError` and keeps the old one. Whoever applies the new config (the flight loop) decides when: PX4
refuses some changes while armed, and that is a state question this module cannot answer.

The names a mission sets and the wire encoding (REAL32 as floats, INT32 bytewise) are the contract's,
fc.contracts.param_wire. Enum parameters are INT32 indices into `ParamSpec.enum`; the failsafe actions use
PX4's numbering (holes are "", unsettable), so a ground station showing PX4's labels shows ours.
"""

from __future__ import annotations

import dataclasses
import math
import re
import typing
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, Literal

from fc.config.tree import FcConfig
from fc.contracts.names import ESTIMATOR_PARAM
from fc.contracts.param_wire import BY_PATH, ParamError, ParamKind, f32, mav_param_type
from fc.contracts.schema import ConfigError, from_dict

MAV_PARAM_TYPE_INT32 = mav_param_type("int32")
MAV_PARAM_TYPE_REAL32 = mav_param_type("float")
_NAME_RE = re.compile(r"[A-Z][A-Z0-9_]{0,15}")
_SEGMENT_RE = re.compile(r"([a-z_][a-z0-9_]*)(?:\[(\d+)\])?")


@dataclass(frozen=True, slots=True)
class ParamSpec:
    """One parameter: its name, the FcConfig leaf it maps to, and (from the field metadata) range and unit.

    `path` is dotted from FcConfig (`nav.takeoff_alt_m`), with `[i]` for a fixed-length tuple element.
    `enum` (int32 only): the Literal value of each index; "" marks an index that is not a value.
    `lo`/`hi`: the range (None = unbounded); `lo_open`: lo itself is excluded.
    """

    name: str
    path: str
    kind: ParamKind
    description: str
    unit: str = ""
    enum: tuple[str, ...] | None = None
    readonly: bool = False
    reason: str = ""  # why it is read-only
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False

    @property
    def mav_type(self) -> int:
        """MAV_PARAM_TYPE on the wire."""
        return mav_param_type(self.kind)


def _segments(path: str) -> tuple[tuple[str, int | None], ...]:
    out = []
    for part in path.split("."):
        m = _SEGMENT_RE.fullmatch(part)
        if m is None:
            raise ValueError(f"bad config path {path!r}")
        out.append((m.group(1), None if m.group(2) is None else int(m.group(2))))
    return tuple(out)


def _field_of(path: str) -> tuple[dataclasses.Field[Any], Any]:
    """The dataclass field a path ends on and the (element) type it holds; ValueError if there is none."""
    cls: Any = FcConfig
    segs = _segments(path)
    for i, (name, idx) in enumerate(segs):
        fields = {f.name: f for f in dataclasses.fields(cls)}
        if name not in fields:
            raise ValueError(f"{path}: {cls.__name__} has no field {name!r}")
        tp = typing.get_type_hints(cls)[name]
        if idx is not None:
            args = typing.get_args(tp)
            if typing.get_origin(tp) is not tuple or Ellipsis in args or idx >= len(args):
                raise ValueError(f"{path}: {name} is not a tuple with element {idx}")
            tp = args[idx]
        if i == len(segs) - 1:
            return fields[name], tp
        if not dataclasses.is_dataclass(tp):
            raise ValueError(f"{path}: {name} is not a section")
        cls = tp
    raise ValueError(f"empty path {path!r}")  # pragma: no cover


def _strip_px4_tag(doc: str) -> str:
    return re.sub(r"\s*\[[A-Z0-9_]+\]$", "", doc)


def _p(name: str, path: str, description: str = "", *, enum: tuple[str, ...] | None = None,
       readonly: str = "") -> ParamSpec:
    """Build one spec, reading range, unit and (if `description` is empty) the doc from the field's metadata.

    `readonly`: non-empty = the parameter is read-only, and this is why.
    """
    if not _NAME_RE.fullmatch(name):
        raise ValueError(f"parameter name {name!r}: 1..16 of [A-Z0-9_], starting with a letter")
    f, tp = _field_of(path)
    meta = f.metadata
    if typing.get_origin(tp) is Literal:
        allowed = typing.get_args(tp)
        values = [v for v in enum or () if v]
        if sorted(values) != sorted(allowed) or len(set(values)) != len(values):
            raise ValueError(f"{name}: enum {enum} must list each of {allowed} exactly once")
        return ParamSpec(name, path, "int32", description, "", tuple(enum or ()), bool(readonly), readonly,
                         0.0, float(len(enum or ()) - 1), False)
    if tp is not float:
        raise ValueError(f"{name}: {path} is {tp!r}; only float and Literal leaves are parameters")
    if enum is not None:
        raise ValueError(f"{name}: enum on a float leaf")
    desc = description or _strip_px4_tag(str(meta.get("doc", "")))
    if not desc:
        raise ValueError(f"{name}: no description and no doc in {path}'s metadata")
    desc = desc[0].upper() + desc[1:]
    lo, hi = meta.get("lo"), meta.get("hi")
    return ParamSpec(name, path, "float", desc, str(meta.get("unit", "")), None, bool(readonly), readonly,
                     None if lo is None else float(lo), None if hi is None else float(hi),
                     bool(meta.get("lo_open", False)))


def _named(path: str, description: str = "") -> ParamSpec:
    """The spec of a parameter whose name is in the wire contract (fc.contracts.param_wire.MISSION_PARAMS)."""
    n = BY_PATH[path]
    return _p(n.name, path, description, enum=n.enum)


_AXES = (("X", "x", "North"), ("Y", "y", "East"), ("Z", "z", "Down"),
         ("ROLL", "roll", "roll"), ("PITCH", "pitch", "pitch"), ("YAW", "yaw", "yaw"))


def _gain_table(tag: str, table: str, title: str) -> Iterator[ParamSpec]:
    for up, axis, label in _AXES:
        yield _p(f"SMC_{tag}_{up}_K", f"gains.{table}.{axis}.k", f"{title} {label}: reaching and integral gain k")
        yield _p(f"SMC_{tag}_{up}_LAM", f"gains.{table}.{axis}.lam", f"{title} {label}: surface slope lambda")
    yield _p(f"SMC_{tag}_DELTA", f"gains.{table}.delta", f"{title}: smoothing width of the integral sign")


def _rules(tag: str, section: str, title: str) -> Iterator[ParamSpec]:
    yield _p(f"SMC_{tag}_RHO", f"{section}.rho", f"{title} loop: reaching exponent rho")
    yield _p(f"SMC_{tag}_SLIN", f"{section}.s_lin", f"{title} loop: linear patch of sig(s)^rho below |s| < s_lin")
    yield _p(f"SMC_{tag}_EPS", f"{section}.eps", f"{title} loop: NT linear damping below |e_dot| < eps")
    yield _p(f"SMC_{tag}_WMAX", f"{section}.w_max", f"{title} loop: integral clamp |w| <= w_max")


_MODEL_RO = "the vehicle model is fixed at start (fc config `model:`); restart the fc to change it"
_EST_RO = "the estimator is built at start (fc config `estimator:`, `ekf:`); restart the fc to change it"
_LINK_RO = "the links read it when they are built (fc config `link:`); restart the fc to change it"

PARAMS: tuple[ParamSpec, ...] = (
    # controller selection
    _named("controller", "Sliding-mode controller"),
    _p("SMC_INNER", "inner_loop", "Inner loop (ideal needs the in-process paper harness)",
       enum=("physical", "ideal"), readonly="only the physical cascade flies over MAVLink"),
    _p("SMC_RATE_HZ", "control_rate_hz", "Control rate: one step per HIL_SENSOR",
       readonly="the control rate is the plant's sensor rate, fixed at start"),
    # gains (paper Tables 2 and 4)
    *_gain_table("ST", "st_smc", "ST-SMC"),
    *_gain_table("NT", "nt_st_smc", "NT-ST-SMC"),
    _p("SMC_NT_GAMMA", "gains.nt_st_smc.gamma", "NT-ST-SMC: exponent gamma = p/q, 1 < gamma < 2"),
    *_rules("POS", "position_rules", "Position"),
    *_rules("ATT", "attitude_rules", "Attitude"),
    _p("SMC_CPOS", "physical.c_pos", "Physical cascade: scale on the position k"),
    _p("SMC_FLT_AMAX", "physical.filter_a_max_rad_s2", "Physical cascade: attitude command filter accel limit"),
    _p("SMC_FLT_WN", "command_filter.wn_rad_s", "Attitude command filter natural frequency"),
    _p("SMC_FLT_ZETA", "command_filter.zeta", "Attitude command filter damping ratio"),
    # position loop limits
    _p("MPC_TILTMAX_AIR", "position.tilt_max_deg", "Maximum tilt of the thrust vector"),
    _p("MPC_THR_MAX", "position.u1_max_frac", "Collective thrust limit as a fraction of the rotors' maximum"),
    _p("SMC_FZ_MIN", "position.f_down_min_g"),
    _p("SMC_COSTILT_MIN", "position.cos_tilt_min"),
    # nav (mode behaviour)
    _named("nav.takeoff_alt_m"),
    _named("nav.takeoff_tol_m"),
    _p("MPC_LAND_SPEED", "nav.land_speed_m_s"),
    _p("RTL_RETURN_ALT", "nav.rtl_alt_m"),
    _p("MPC_XY_P", "nav.k_goto_1_s"),
    _p("NAV_ACC_RAD", "nav.acceptance_radius_m"),
    _p("MPC_THR_MIN", "nav.idle_throttle"),
    _p("COM_DISARM_LAND", "nav.disarm_land_s"),
    _p("COM_DISARM_PRFLT", "nav.disarm_preflight_s"),
    _p("LNDMC_TRIG_TIME", "nav.land_detect_s"),
    _p("COM_ARM_TILT", "nav.max_tilt_arm_deg"),
    _p("COM_STATE_TOUT", "nav.state_timeout_s"),
    # APF avoidance (control.md 4.3)
    _named("apf.variant", "Avoidance field variant"),
    _named("apf.k_p_1_s"),
    _named("apf.eta_m3_s"),
    _named("apf.rho_0_m"),
    _named("apf.k_t"),
    _named("apf.a_max_m_s2"),
    _named("apf.t_h_s"),
    _named("apf.kappa_m_s"),
    _named("apf.v_max_m_s"),
    _named("apf.vz_max_m_s"),
    _named("apf.r_uav_m"),
    _named("apf.rho_min_m"),
    _named("apf.tangent_min"),
    _named("apf.lm_speed_m_s", "Local minimum (stall): speed below this ..."),
    _named("apf.lm_dist_m", "Local minimum (stall): ... farther than this from the target ..."),
    _named("apf.lm_stall_s", "Local minimum (stall): ... for this long"),
    _named("apf.lm_progress_m", "Local minimum (no progress): less than this ..."),
    _named("apf.lm_window_s", "Local minimum (no progress): ... in this window"),
    _named("apf.escape_s", "Local-minimum escape duration (0 disables escapes)"),
    _named("apf.escape_offset_m", "Local-minimum escape sub-goal offset"),
    _named("apf.rate_hz", "Planner rate (runs every round(SMC_RATE_HZ / APF_RATE_HZ) steps)"),
    _named("apf.vo_t_h_s", "Sidestep horizon: closest approaches within this are acted on (0: off)"),
    _named("apf.vo_margin_m"),
    _named("apf.vo_k"),
    _named("apf.vo_lag_s"),
    _named("apf.vo_eta_m3_s"),
    _named("apf.pln_nodes"),
    _named("apf.pln_slice"),
    _named("apf.pln_grid_m"),
    _named("apf.pln_margin_m"),
    _named("apf.pln_horizon_s"),
    _named("apf.pln_radius_m"),
    _named("apf.pln_speed_m_s"),
    _named("apf.pln_stuck_s"),
    _named("apf.pln_ttc_s"),
    _named("apf.pln_replan_s"),
    _named("apf.pln_kp_1_s"),
    _named("apf.pln_mem_s"),
    # APF -> SMC reference generator (control.md 4.4)
    _p("REF_WR", "refgen.w_r_rad_s", "Reference generator natural frequency"),
    _p("REF_AMAX", "refgen.a_max_m_s2", "Reference generator |a_d| limit (norm)"),
    _p("REF_VMAX", "refgen.v_max_m_s", "Reference generator horizontal |v_d| limit"),
    _p("REF_VZMAX", "refgen.vz_max_m_s", "Reference generator vertical |v_d,z| limit"),
    _p("REF_LEASH", "refgen.leash_m", "Reference generator leash |x_d - p|"),
    # failsafes (PX4 numbering for the actions)
    _p("COM_OF_LOSS_T", "failsafe.offboard_loss_s"),
    _p("COM_OBL_RC_ACT", "failsafe.offboard_loss_action", "Offboard loss action (PX4 values: 3 Return, 4 Land, 5 Hold)",
       enum=("", "", "", "rtl", "land", "hold")),
    _p("COM_DL_LOSS_T", "failsafe.gcs_loss_s"),
    _p("NAV_DLL_ACT", "failsafe.gcs_loss_action", "GCS link loss action (PX4 values: 0 off, 1 Hold, 2 Return, 3 Land)",
       enum=("off", "hold", "rtl", "land")),
    _p("COM_FAIL_ACT_T", "failsafe.action_delay_s"),
    _p("FT_LOSS_T", "failsafe.target_loss_s"),
    _p("COM_POS_FS_EPH", "failsafe.pos_fs_eph_m"),
    # links
    _p("MAV_GCS_SYSID", "link.gcs_sysid"),
    _p("MAV_API_SYSID", "link.api_sysid"),
    _p("MAV_PROTO_V1", "link.mavlink1", "MAVLink 1 frames (0 drop, 1 accept; never on a signed-only link)",
       enum=("drop", "accept"), readonly=_LINK_RO),
    _p("MAV_UNKNOWN_MSG", "link.unknown_msgs", "Unknown message ids (0 drop, 1 accept)",
       enum=("drop", "accept"), readonly=_LINK_RO),
    _p("MAV_GCS_SIGN", "link.gcs_signing", "GCS link signing (0 auto: signed-only with a key, 1 required, 2 off)",
       enum=("auto", "required", "off"), readonly=_LINK_RO),
    _p("MAV_API_SIGN", "link.api_signing", "API link signing (0 auto, 1 required, 2 off: unsigned, loopback only)",
       enum=("auto", "required", "off"), readonly=_LINK_RO),
    _p("MAV_SIGN_SETUP", "link.signing_setup", "Link accepting SETUP_SIGNING from 127.0.0.1 (0 off, 1 GCS, 2 API)",
       enum=("off", "gcs", "api"), readonly=_LINK_RO),
    # geofence about home (PX4 numbering for the action; 4 Terminate is a hole: refused)
    _p("GF_ACTION", "fence.action", "Geofence breach action (PX4 values: 0 None, 1 Warning, 2 Hold, 3 Return, 5 Land)",
       enum=("none", "warn", "hold", "rtl", "", "land")),
    _p("GF_MAX_HOR_DIST", "fence.max_hor_dist_m"),
    _p("GF_MAX_VER_DIST", "fence.max_ver_dist_m"),
    _named("fence.box_n_min_m"),
    _named("fence.box_n_max_m"),
    _named("fence.box_e_min_m"),
    _named("fence.box_e_max_m"),
    _named("fence.box_d_min_m"),
    _named("fence.box_d_max_m"),
    _p("GF_MARGIN", "fence.margin_m"),
    # follow-target (PX4's FLW_TGT_*, as MAVSDK's follow_me plugin reads and sets them; fc/flight/follow.py)
    _p("FLW_TGT_DST", "follow.distance_m"),
    _p("FLW_TGT_HT", "follow.height_m"),
    _p("FLW_TGT_FA", "follow.angle_deg"),
    _p("FLW_TGT_RS", "follow.responsiveness"),
    _p("FLW_TGT_ALT_M", "follow.alt_mode", "Follow altitude mode (PX4 values: 0 2D, 1 2D + terrain, 2 3D)",
       enum=("2d", "terrain", "3d")),
    _p("FLW_TGT_MAX_VEL", "follow.max_vel_m_s"),
    # the estimator (PX4 EKF2 names and units; fc/estimation/config.py)
    _p(ESTIMATOR_PARAM, "estimator", "Estimator flown on (0 truth: the sim's HIL_STATE_QUATERNION, 1 the onboard EKF)",
       enum=("truth", "ekf"), readonly=_EST_RO),
    _p("EKF2_GYR_NOISE", "ekf.gyr_noise"),
    _p("EKF2_ACC_NOISE", "ekf.acc_noise"),
    _p("EKF2_GYR_B_NOISE", "ekf.gyr_b_noise"),
    _p("EKF2_ACC_B_NOISE", "ekf.acc_b_noise"),
    _p("EKF2_GPS_P_NOISE", "ekf.gps_p_noise"),
    _p("EKF2_GPS_V_NOISE", "ekf.gps_v_noise"),
    _p("EKF2_BARO_NOISE", "ekf.baro_noise"),
    _p("EKF2_HEAD_NOISE", "ekf.head_noise"),
    _p("EKF2_MAG_DECL", "ekf.mag_decl_deg"),
    _p("EKF2_GPS_P_GATE", "ekf.gps_p_gate"),
    _p("EKF2_GPS_V_GATE", "ekf.gps_v_gate"),
    _p("EKF2_BARO_GATE", "ekf.baro_gate"),
    _p("EKF2_HDG_GATE", "ekf.hdg_gate"),
    _p("EKF2_FILTER_HZ", "ekf.filter_rate_hz", readonly=_EST_RO),
    _p("EKF2_ALIGN_T", "ekf.align_s", readonly=_EST_RO),
    _p("EKF2_VALID_T", "ekf.valid_s", readonly=_EST_RO),
    _p("EKF2_NOAID_T", "ekf.noaid_tout_s", "Without GPS fused this long the horizontal solution is invalid "
                                           "(PX4's EKF2_NOAID_TOUT, in seconds here)"),
    _p("EKF2_GPS_TOUT", "ekf.gps_tout_s"),
    _p("EKF2_HPOS_ACC", "ekf.hpos_acc_max_m"),
    _p("EKF2_TAU_VEL", "ekf.tau_vel_s"),
    _p("EKF2_TAU_POS", "ekf.tau_pos_s"),
    _p("IMU_GYRO_CUTOFF", "ekf.gyro_cutoff_hz"),
    # vehicle model the model-based laws assume: readable, fixed at start
    _p("MDL_MASS", "model.mass_kg", "Vehicle mass", readonly=_MODEL_RO),
    _p("MDL_IXX", "model.inertia_kg_m2[0]", "Vehicle inertia Ixx (FRD)", readonly=_MODEL_RO),
    _p("MDL_IYY", "model.inertia_kg_m2[1]", "Vehicle inertia Iyy (FRD)", readonly=_MODEL_RO),
    _p("MDL_IZZ", "model.inertia_kg_m2[2]", "Vehicle inertia Izz (FRD)", readonly=_MODEL_RO),
    _p("MDL_ARM", "model.arm_m", readonly=_MODEL_RO),
    _p("MDL_CT", "model.c_thrust_n_s2", readonly=_MODEL_RO),
    _p("MDL_CD", "model.c_drag_nm_s2", readonly=_MODEL_RO),
    _p("MDL_JR", "model.rotor_inertia_kg_m2", "Rotor inertia J_tp", readonly=_MODEL_RO),
    _p("MDL_TAU", "model.tau_motor_s", readonly=_MODEL_RO),
    _p("MDL_TWR", "model.thrust_to_weight", "Thrust-to-weight ratio (sets Omega_max)", readonly=_MODEL_RO),
    _p("MDL_OMG_MIN", "model.omega_min_rad_s", "Minimum rotor speed", readonly=_MODEL_RO),
    _p("MDL_DRAG", "model.drag_n_s_m", readonly=_MODEL_RO),
    _p("MDL_RADIUS", "model.radius_m", readonly=_MODEL_RO),
)


@dataclass(frozen=True, slots=True)
class CrossRule:
    """An invariant between leaves that no single range expresses (PX4: checked on PARAM_SET)."""

    params: tuple[str, ...]  # the parameters it involves
    text: str  # the invariant in parameter names, and why
    holds: Callable[[FcConfig], bool]


# Only real invariants: each one, broken, makes the vehicle misbehave whatever the tuning. (APF_RHOMIN <
# APF_RHO0 is ApfConfig.validate and applies through from_dict.)
RULES: tuple[CrossRule, ...] = (
    CrossRule(("NAV_MC_ALT_RAD", "MIS_TAKEOFF_ALT"),
              "NAV_MC_ALT_RAD < MIS_TAKEOFF_ALT (else the takeoff is complete on the ground)",
              lambda c: c.nav.takeoff_tol_m < c.nav.takeoff_alt_m),
    CrossRule(("SMC_NT_GAMMA",), "SMC_NT_GAMMA < 2 (the NT law needs 1 < gamma < 2, fc/control/smc.py SmcGains)",
              lambda c: c.gains.nt_st_smc.gamma < 2.0),
    CrossRule(("APF_RATE_HZ", "SMC_RATE_HZ"), "APF_RATE_HZ <= SMC_RATE_HZ (the planner runs on control steps)",
              lambda c: c.apf.rate_hz <= c.control_rate_hz),
    CrossRule(("MPC_THR_MIN", "MDL_TWR"),
              "MPC_THR_MIN < 1/sqrt(MDL_TWR) (idle rotors must not lift the vehicle; u = Omega/Omega_max)",
              lambda c: c.nav.idle_throttle**2 * c.model.thrust_to_weight < 1.0),
    CrossRule(("MPC_THR_MAX", "MDL_TWR"), "MPC_THR_MAX > 1/MDL_TWR (the thrust limit must exceed the hover thrust)",
              lambda c: c.position.u1_max_frac * c.model.thrust_to_weight > 1.0),
)


def broken_rules(cfg: FcConfig) -> tuple[CrossRule, ...]:
    """The rules of `RULES` that `cfg` violates (empty for a good config)."""
    return tuple(r for r in RULES if not r.holds(cfg))


def _get(obj: Any, segs: tuple[tuple[str, int | None], ...]) -> Any:
    for name, idx in segs:
        obj = getattr(obj, name)
        if idx is not None:
            obj = obj[idx]
    return obj


def _replace(obj: Any, segs: tuple[tuple[str, int | None], ...], leaf: Any) -> Any:
    """A copy of the frozen tree `obj` with the leaf at `segs` set to `leaf` (dataclasses.replace per level)."""
    (name, idx), rest = segs[0], segs[1:]
    cur = getattr(obj, name)
    child = cur if idx is None else cur[idx]
    new_child = _replace(child, rest, leaf) if rest else leaf
    new = new_child if idx is None else (*cur[:idx], new_child, *cur[idx + 1:])
    return dataclasses.replace(obj, **{name: new})


def _fmt_range(spec: ParamSpec) -> str:
    lo = "-inf" if spec.lo is None else f"{spec.lo:g}"
    hi = "inf" if spec.hi is None else f"{spec.hi:g}"
    return f"{'(' if spec.lo_open else '['}{lo}, {hi}]" + (f" {spec.unit}" if spec.unit else "")


class ParamStore:
    """The parameter view of one FcConfig; `set` replaces the config only when the whole new tree is valid."""

    __slots__ = ("_cfg", "_index", "_names", "_segs", "_specs")

    def __init__(self, cfg: FcConfig, specs: tuple[ParamSpec, ...] = PARAMS) -> None:
        broken = broken_rules(cfg)
        if broken:
            raise ConfigError("config breaks " + "; ".join(r.text for r in broken))
        self._cfg = cfg
        self._specs = specs
        self._names = tuple(s.name for s in specs)
        self._index = {n: i for i, n in enumerate(self._names)}
        if len(self._index) != len(specs):
            raise ValueError("duplicate parameter names")
        self._segs = tuple(_segments(s.path) for s in specs)

    @property
    def cfg(self) -> FcConfig:
        """The current configuration."""
        return self._cfg

    @property
    def count(self) -> int:
        """PARAM_VALUE.param_count."""
        return len(self._specs)

    def names(self) -> tuple[str, ...]:
        """All names in a stable order; the position is PARAM_VALUE.param_index."""
        return self._names

    def index_of(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise ParamError(f"unknown parameter {name!r}") from None

    def name_at(self, index: int) -> str:
        """The name at a PARAM_REQUEST_READ param_index."""
        if not 0 <= index < len(self._names):
            raise ParamError(f"no parameter at index {index} (count {len(self._names)})")
        return self._names[index]

    def spec(self, name: str) -> ParamSpec:
        return self._specs[self.index_of(name)]

    def get(self, name: str) -> float | int:
        """The current value: a float, or for an enum the index of the config's string."""
        i = self.index_of(name)
        spec, value = self._specs[i], _get(self._cfg, self._segs[i])
        if spec.enum is not None:
            return spec.enum.index(value)
        return float(value)

    def set(self, name: str, value: float) -> FcConfig:
        """Set one parameter; returns the new config (also kept as `cfg`) or raises ParamError (cfg unchanged)."""
        i = self.index_of(name)
        spec = self._specs[i]
        if spec.readonly:
            raise ParamError(f"{name} is read-only: {spec.reason}")
        leaf = self._leaf(spec, value)
        try:
            cfg = _replace(self._cfg, self._segs[i], leaf)
            cfg = from_dict(FcConfig, dataclasses.asdict(cfg))
        except ConfigError as exc:
            raise ParamError(f"{name}: rejected by the config check: {exc}") from exc
        broken = broken_rules(cfg)
        if broken:
            raise ParamError(f"{name} = {value}: breaks " + "; ".join(r.text for r in broken))
        self._cfg = cfg
        return cfg

    @staticmethod
    def _leaf(spec: ParamSpec, value: float) -> Any:
        """The config value for a wire value: checked type, finiteness, range, enum."""
        name = spec.name
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParamError(f"{name}: must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ParamError(f"{name}: must be a finite number, got {value}")
        if spec.kind == "int32":
            if isinstance(value, float) and not value.is_integer():
                raise ParamError(f"{name}: must be an integer, got {value}")
            n = int(value)
            enum = spec.enum or ()
            if not 0 <= n < len(enum) or not enum[n]:
                allowed = ", ".join(f"{k} {v}" for k, v in enumerate(enum) if v)
                raise ParamError(f"{name}: unknown value {n} (allowed: {allowed})")
            return enum[n]
        x = float(value)
        # a ground station sends REAL32: its rendering of a bound (0.01 -> 0.0099999998) is that bound
        if spec.lo is not None and x < spec.lo and not spec.lo_open and f32(x) == f32(spec.lo):
            x = spec.lo
        if spec.hi is not None and x > spec.hi and f32(x) == f32(spec.hi):
            x = spec.hi
        below = spec.lo is not None and (x <= spec.lo if spec.lo_open else x < spec.lo)
        if below or (spec.hi is not None and x > spec.hi):
            raise ParamError(f"{name}: must be in {_fmt_range(spec)}, got {value}")
        return x
