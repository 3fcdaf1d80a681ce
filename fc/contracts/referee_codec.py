"""The sim referee's report on the wire (`quadsitl/v{v}/sim/referee`): key, `Report`, encoder, strict decoder. Pure.

One compact UTF-8 JSON object per report with exactly the fields of `Report` (`p_ned_m` a list of 3);
`decode_report` checks keys, types, finiteness, ranges and the invariants between fields, and never raises.
"""

from __future__ import annotations

import json
import math
from typing import Any, NamedTuple

from fc.contracts.strict_json import strict_loads
from fc.contracts.types import Quat, Vec3

MAX_REPORT_BYTES = 4096  # a report is about 250 bytes; anything much bigger is not one
MAX_ID_CHARS = 64
MAX_INT = 2**63 - 1
MAX_ABS_VALUE = 1e9  # bound of every float of a report (times [s], clearance and position [m])
_ROUND = 6  # decimals of tilt [deg], position [m] and quaternion on the wire (clearance and times are sent exactly)
Q_NORM2_TOL = 1e-4  # | |q|^2 - 1 | of a report's quaternion (rounded to _ROUND decimals) must be below this


def referee_key(vehicle: int) -> str:
    """Key of the referee reports of vehicle `vehicle` (its MAVLink system id, 1..255)."""
    if type(vehicle) is not int or not 1 <= vehicle <= 255:
        raise ValueError(f"vehicle must be a MAVLink system id in 1..255, not {vehicle!r}")
    return f"quadsitl/v{vehicle}/sim/referee"


class Report(NamedTuple):
    """One referee report: the physics steps of the sim-time interval [t0_s, t1_s)."""

    seq: int  # 0, 1, 2, ... per sim process
    t0_s: float  # sim time [s] (HIL_SENSOR time_usec * 1e-6)
    t1_s: float
    min_clearance_m: float | None  # min over the interval's steps; None when no obstacles were known
    nearest_id: str | None  # the obstacle that gave it
    contact: bool  # clearance < 0 at some step of the interval
    collided: bool  # contact at any time since the sim started
    max_tilt_deg: float  # max angle between body z and world z over the interval
    periods: int  # control periods in the interval
    saturated_periods: int  # of those, armed with some motor command <= 0 or >= 1
    p_ned_m: Vec3  # true position at t1_s
    drops: int  # obstacle payloads dropped so far (all classes)
    q_wxyz: Quat = (1.0, 0.0, 0.0, 0.0)  # true attitude (FRD -> NED) at t1_s, unit


def encode_report(report: Report) -> bytes:
    """The compact JSON payload of a report (what json.dumps gives, formatted directly: 5x faster). Raises
    ValueError on a non-finite value."""
    p = report.p_ned_m
    q = report.q_wxyz
    mc = report.min_clearance_m
    floats = (float(report.t0_s), float(report.t1_s), round(float(report.max_tilt_deg), _ROUND),
              round(float(p[0]), _ROUND), round(float(p[1]), _ROUND), round(float(p[2]), _ROUND),
              0.0 if mc is None else float(mc), round(float(q[0]), _ROUND), round(float(q[1]), _ROUND),
              round(float(q[2]), _ROUND), round(float(q[3]), _ROUND))
    if not all(map(math.isfinite, floats)):
        raise ValueError(f"referee report with a non-finite value: {report}")
    t0, t1, tilt, pn, pe, pd, c, qw, qx, qy, qz = floats
    nid = report.nearest_id
    text = (f'{{"seq":{int(report.seq)},"t0_s":{t0!r},"t1_s":{t1!r},'
            f'"min_clearance_m":{"null" if mc is None else repr(c)},'
            f'"nearest_id":{"null" if nid is None else json.dumps(nid, ensure_ascii=False)},'
            f'"contact":{"true" if report.contact else "false"},"collided":{"true" if report.collided else "false"},'
            f'"max_tilt_deg":{tilt!r},"periods":{int(report.periods)},'
            f'"saturated_periods":{int(report.saturated_periods)},"p_ned_m":[{pn!r},{pe!r},{pd!r}],'
            f'"drops":{int(report.drops)},"q_wxyz":[{qw!r},{qx!r},{qy!r},{qz!r}]}}')
    return text.encode("utf-8")


class _BadReportError(Exception):
    """Internal: the payload is not a report."""


_KEYS = frozenset(Report._fields)


def _num(x: Any, lo: float = -MAX_ABS_VALUE, hi: float = MAX_ABS_VALUE) -> float:
    """A JSON number (int or float, never bool) in [lo, hi], as float."""
    if type(x) is float or type(x) is int:
        v = float(x)
        if lo <= v <= hi:  # NaN fails
            return v
    raise _BadReportError


def _count(x: Any) -> int:
    if type(x) is not int or not 0 <= x <= MAX_INT:
        raise _BadReportError
    return x


def decode_report(payload: bytes) -> Report | None:
    """A referee payload as a Report; None for anything that is not exactly one. Never raises."""
    try:
        if not isinstance(payload, (bytes, bytearray, memoryview)) or len(payload) > MAX_REPORT_BYTES:
            return None
        obj = strict_loads(bytes(payload).decode("utf-8"))
        if type(obj) is not dict or obj.keys() != _KEYS:
            return None
        seq = _count(obj["seq"])
        t0, t1 = _num(obj["t0_s"]), _num(obj["t1_s"])
        mc, nid = obj["min_clearance_m"], obj["nearest_id"]
        if mc is None:
            if nid is not None:
                return None
        else:
            mc = _num(mc)
            if type(nid) is not str or not 0 < len(nid) <= MAX_ID_CHARS or not nid.isprintable():
                return None
        contact, collided = obj["contact"], obj["collided"]
        if type(contact) is not bool or type(collided) is not bool:
            return None
        if contact != (mc is not None and mc < 0.0) or (contact and not collided):
            return None
        tilt = _num(obj["max_tilt_deg"], 0.0, 180.0)
        periods, sat = _count(obj["periods"]), _count(obj["saturated_periods"])
        p = obj["p_ned_m"]
        if t1 < t0 or sat > periods or type(p) is not list or len(p) != 3:
            return None
        pos = (_num(p[0]), _num(p[1]), _num(p[2]))
        drops = _count(obj["drops"])
        qa = obj["q_wxyz"]
        if type(qa) is not list or len(qa) != 4:
            return None
        q = (_num(qa[0], -1.0, 1.0), _num(qa[1], -1.0, 1.0), _num(qa[2], -1.0, 1.0), _num(qa[3], -1.0, 1.0))
        if not abs(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] - 1.0) < Q_NORM2_TOL:
            return None
    except (_BadReportError, ValueError, RecursionError, TypeError):  # JSON, UTF-8, int-digit limit
        return None
    return Report(seq, t0, t1, mc, nid, contact, collided, tilt, periods, sat, pos, drops, q)
