"""PX4-style parameters on the wire: the names a mission sets, the value encoding, the param_id. Pure.

`MISSION_PARAMS` is where those names are written (fc.config.params builds its specs for these paths from
it; the gcs sends them). Wire format (`mavlink_parameters.cpp`, MAVSDK): REAL32 values are floats, INT32
values bytewise (PARAM_ENCODE_BYTEWISE: the float whose four bytes are the int's little-endian bytes).
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal

from fc.contracts.mav import mav
from fc.contracts.names import APF_VARIANTS, CONTROLLERS

PARAM_ID_LEN = 16  # PARAM_VALUE.param_id: char[16], NUL-padded, no NUL when all 16 are used
HASH_CHECK = "_HASH_CHECK"  # PX4's hash of the parameter set (mavlink_parameters.cpp HASH_PARAM), read by QGC
HASH_CHECK_INDEX = (1 << 16) - 1  # its PARAM_VALUE.param_index: PX4's -1 in the uint16 field (MAVSDK skips it)
_U32 = 0xFFFFFFFF
_INT32_MIN, _INT32_MAX = -(2**31), 2**31 - 1

ParamKind = Literal["float", "int32"]


class ParamError(ValueError):
    """A parameter read or write was refused; the message is the reason (names the parameter)."""


@dataclass(frozen=True, slots=True)
class ParamName:
    """A parameter's name and its FcConfig path; `enum` (INT32 parameters): the value of each index."""

    name: str
    path: str
    enum: tuple[str, ...] | None = None

    @property
    def kind(self) -> ParamKind:
        return "float" if self.enum is None else "int32"


# The parameters a mission file sets (fc/contracts/mission_file.config_overrides), in the fc's table order.
MISSION_PARAMS: tuple[ParamName, ...] = (
    ParamName("SMC_MODE", "controller", CONTROLLERS),
    ParamName("MIS_TAKEOFF_ALT", "nav.takeoff_alt_m"),
    ParamName("NAV_MC_ALT_RAD", "nav.takeoff_tol_m"),  # read by the gcs: the fc's takeoff-complete tolerance
    ParamName("APF_VARIANT", "apf.variant", APF_VARIANTS),
    ParamName("APF_KP", "apf.k_p_1_s"),
    ParamName("APF_ETA", "apf.eta_m3_s"),
    ParamName("APF_RHO0", "apf.rho_0_m"),
    ParamName("APF_KT", "apf.k_t"),
    ParamName("APF_AMAX", "apf.a_max_m_s2"),
    ParamName("APF_TH", "apf.t_h_s"),
    ParamName("APF_KAPPA", "apf.kappa_m_s"),
    ParamName("APF_VMAX", "apf.v_max_m_s"),
    ParamName("APF_VZMAX", "apf.vz_max_m_s"),
    ParamName("APF_RUAV", "apf.r_uav_m"),
    ParamName("APF_RHOMIN", "apf.rho_min_m"),
    ParamName("APF_TAN_MIN", "apf.tangent_min"),
    ParamName("APF_LM_SPD", "apf.lm_speed_m_s"),
    ParamName("APF_LM_DIST", "apf.lm_dist_m"),
    ParamName("APF_LM_STALL", "apf.lm_stall_s"),
    ParamName("APF_LM_PROG", "apf.lm_progress_m"),
    ParamName("APF_LM_WIN", "apf.lm_window_s"),
    ParamName("APF_ESC_T", "apf.escape_s"),
    ParamName("APF_ESC_OFS", "apf.escape_offset_m"),
    ParamName("APF_RATE_HZ", "apf.rate_hz"),
    ParamName("APF_VO_TH", "apf.vo_t_h_s"),
    ParamName("APF_VO_MARGIN", "apf.vo_margin_m"),
    ParamName("APF_VO_K", "apf.vo_k"),
    ParamName("APF_VO_LAG", "apf.vo_lag_s"),
    ParamName("APF_VO_ETA", "apf.vo_eta_m3_s"),
    ParamName("APF_PLN_NODES", "apf.pln_nodes"),
    ParamName("APF_PLN_SLICE", "apf.pln_slice"),
    ParamName("APF_PLN_GRID", "apf.pln_grid_m"),
    ParamName("APF_PLN_MARGIN", "apf.pln_margin_m"),
    ParamName("APF_PLN_HOR", "apf.pln_horizon_s"),
    ParamName("APF_PLN_RAD", "apf.pln_radius_m"),
    ParamName("APF_PLN_SPD", "apf.pln_speed_m_s"),
    ParamName("APF_PLN_STUCK", "apf.pln_stuck_s"),
    ParamName("APF_PLN_TTC", "apf.pln_ttc_s"),
    ParamName("APF_PLN_REPLAN", "apf.pln_replan_s"),
    ParamName("APF_PLN_KP", "apf.pln_kp_1_s"),
    ParamName("APF_PLN_MEM", "apf.pln_mem_s"),
    ParamName("GF_BOX_N_MIN", "fence.box_n_min_m"),  # a mission's arena (plus a margin) as the fence box
    ParamName("GF_BOX_N_MAX", "fence.box_n_max_m"),
    ParamName("GF_BOX_E_MIN", "fence.box_e_min_m"),
    ParamName("GF_BOX_E_MAX", "fence.box_e_max_m"),
    ParamName("GF_BOX_D_MIN", "fence.box_d_min_m"),
    ParamName("GF_BOX_D_MAX", "fence.box_d_max_m"),
)
BY_PATH: dict[str, ParamName] = {p.path: p for p in MISSION_PARAMS}
TAKEOFF_TOL = BY_PATH["nav.takeoff_tol_m"].name


def mav_param_type(kind: ParamKind) -> int:
    """MAV_PARAM_TYPE on the wire of a parameter of `kind`."""
    return mav.MAV_PARAM_TYPE_INT32 if kind == "int32" else mav.MAV_PARAM_TYPE_REAL32


def f32(x: float) -> float:
    """`x` rounded to the nearest float32 (what a REAL32 parameter holds)."""
    return float(struct.unpack("<f", struct.pack("<f", x))[0])


def encode_value(kind: ParamKind, value: float) -> float:
    """PARAM_VALUE.param_value: a REAL32 as the nearest float32, an INT32 bytewise (PARAM_ENCODE_BYTEWISE).

    Bytewise values in the float32 signalling-NaN ranges (0x7F800001..0x7FBFFFFF and the negatives) do not
    survive Python's float conversion; every int parameter here is a small enum index.
    """
    if kind == "int32":
        if isinstance(value, bool) or not float(value).is_integer() or not _INT32_MIN <= value <= _INT32_MAX:
            raise ParamError(f"not an int32: {value!r}")
        return float(struct.unpack("<f", struct.pack("<i", int(value)))[0])
    if kind == "float":
        return f32(float(value))
    raise ParamError(f"unknown parameter kind {kind!r}")


def decode_value(kind: ParamKind, wire_float: float, wire_type: int) -> float | int:
    """The value of a PARAM_SET for a parameter of `kind`; ParamError if `wire_type` does not match it."""
    if kind not in ("int32", "float"):
        raise ParamError(f"unknown parameter kind {kind!r}")
    expected = mav_param_type(kind)
    if wire_type != expected:
        raise ParamError(f"param_type {wire_type} for a {kind} parameter (expected {expected})")
    if kind == "int32":
        return int(struct.unpack("<i", struct.pack("<f", wire_float))[0])
    return f32(wire_float)


def param_id_bytes(name: str) -> bytes:
    """PARAM_VALUE.param_id: ASCII, NUL-padded to 16 bytes."""
    raw = name.encode("ascii")
    if len(raw) > PARAM_ID_LEN:
        raise ParamError(f"parameter id longer than {PARAM_ID_LEN}: {name!r}")
    return raw.ljust(PARAM_ID_LEN, b"\0")


def param_id_str(raw: bytes | bytearray | str) -> str:
    """The name in a received param_id (bytes or str, as pymavlink gives it): cut at the first NUL."""
    if isinstance(raw, (bytes, bytearray)):
        raw = bytes(raw).split(b"\0", 1)[0].decode("ascii", errors="replace")
    return raw.split("\0", 1)[0]


def crc32_part(data: bytes, crc: int) -> int:
    """PX4's crc32part / QGC's QGC::crc32: CRC-32 continued from `crc`, without zlib's pre- and post-inversion."""
    return zlib.crc32(data, crc ^ _U32) ^ _U32


def hash_check(params: Iterable[tuple[str, ParamKind, float]]) -> int:
    """PX4's param_hash_check, which QGC's cache check recomputes: CRC-32 over (name bytes, the value's 4 bytes:
    int32 or float32, little-endian) of every parameter in name order, from 0."""
    crc = 0
    for name, kind, value in sorted(params):
        crc = crc32_part(name.encode("ascii"), crc)
        crc = crc32_part(struct.pack("<i", int(value)) if kind == "int32" else struct.pack("<f", value), crc)
    return crc


def uint32_as_float(u: int) -> float:
    """A UINT32 PARAM_VALUE bytewise (the float with the uint32's bytes); a signalling-NaN pattern loses its
    quiet bit on the way (see encode_value), so 1 hash in ~500 reaches QGC changed (QGC then loads every value)."""
    return float(struct.unpack("<f", struct.pack("<I", u & _U32))[0])
