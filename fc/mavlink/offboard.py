"""Offboard setpoints (SET_POSITION_TARGET_LOCAL_NED) and FOLLOW_TARGET: validated, then to the controller. Pure.

`offboard_setpoint` refuses what we do not fly (force, partial axis masks, body-frame positions, other
frames) and values out of range, with the reason; a refusal is counted and told once per reason.
"""

from __future__ import annotations

import math
from typing import Any

from fc.contracts.mav import mav
from fc.contracts.types import Obstacle, OffboardSetpoint
from fc.flight.controller import FlightController
from fc.flight.geofence import FenceVerdict
from fc.flight.mission import ALT_LIMIT_M
from fc.mavlink.builders import VehicleView, yaw_rad
from fc.mavlink.routing import Address, Handler, Rejections, Reply
from fc.mavlink.telemetry import LinkState

MASK_POS = (mav.POSITION_TARGET_TYPEMASK_X_IGNORE | mav.POSITION_TARGET_TYPEMASK_Y_IGNORE
            | mav.POSITION_TARGET_TYPEMASK_Z_IGNORE)
MASK_VEL = (mav.POSITION_TARGET_TYPEMASK_VX_IGNORE | mav.POSITION_TARGET_TYPEMASK_VY_IGNORE
            | mav.POSITION_TARGET_TYPEMASK_VZ_IGNORE)
MASK_ACC = (mav.POSITION_TARGET_TYPEMASK_AX_IGNORE | mav.POSITION_TARGET_TYPEMASK_AY_IGNORE
            | mav.POSITION_TARGET_TYPEMASK_AZ_IGNORE)
MASK_FORCE = mav.POSITION_TARGET_TYPEMASK_FORCE_SET
MASK_YAW = mav.POSITION_TARGET_TYPEMASK_YAW_IGNORE
MASK_YAW_RATE = mav.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
FRAMES = (mav.MAV_FRAME_LOCAL_NED, mav.MAV_FRAME_BODY_NED)
MAX_DOWN_M, MAX_HORIZONTAL_M = 10_000.0, 100_000.0
MAX_HORIZONTAL_SPEED_M_S, MAX_VERTICAL_SPEED_M_S, MAX_ACCEL_M_S2 = 50.0, 20.0, 50.0
FOLLOW_TARGET_VEL = 2  # FOLLOW_TARGET.est_capabilities bit: vel is valid
FOLLOW_TARGET_ID = "follow_target"


def _position(msg: Any) -> tuple[float, float, float]:
    return float(msg.x), float(msg.y), float(msg.z)


def _velocity(msg: Any) -> tuple[float, float, float]:
    return float(msg.vx), float(msg.vy), float(msg.vz)


def _acceleration(msg: Any) -> tuple[float, float, float]:
    return float(msg.afx), float(msg.afy), float(msg.afz)


AXIS_GROUPS = ((MASK_POS, _position), (MASK_VEL, _velocity), (MASK_ACC, _acceleration))


def offboard_setpoint(msg: Any, yaw_rad: float) -> OffboardSetpoint | str:
    """A validated offboard setpoint from SET_POSITION_TARGET_LOCAL_NED, or the reason it is refused."""
    mask = msg.type_mask
    frame = msg.coordinate_frame
    if frame not in FRAMES:
        return f"frame {frame} unsupported"
    if mask & MASK_FORCE:
        return "force setpoints unsupported"
    groups: list[tuple[float, float, float] | None] = []
    for bits, read in AXIS_GROUPS:
        used = mask & bits
        if used == bits:
            groups.append(None)
            continue
        if used != 0:
            return "partial axis masks unsupported"
        vals = read(msg)
        if not all(math.isfinite(x) for x in vals):
            return "non-finite value"
        groups.append(vals)
    p, v, a = groups
    if p is None and v is None and a is None:
        return "nothing to control"
    if p is not None and (abs(p[2]) > MAX_DOWN_M or math.hypot(p[0], p[1]) > MAX_HORIZONTAL_M):
        return "position out of range"
    if v is not None and (math.hypot(v[0], v[1]) > MAX_HORIZONTAL_SPEED_M_S or abs(v[2]) > MAX_VERTICAL_SPEED_M_S):
        return "velocity out of range"
    if a is not None and math.sqrt(sum(x * x for x in a)) > MAX_ACCEL_M_S2:
        return "acceleration out of range"
    if frame == mav.MAV_FRAME_BODY_NED:  # body-yaw-aligned axes (PX4's BODY_NED): rotate by the current yaw
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)

        def rot(u: tuple[float, ...] | None) -> tuple[float, float, float] | None:
            return None if u is None else (c * u[0] - s * u[1], s * u[0] + c * u[1], u[2])

        v, a = rot(v), rot(a)
        if p is not None:
            return "body-frame positions unsupported"
    yaw = None if mask & MASK_YAW else float(msg.yaw)
    rate = None if mask & MASK_YAW_RATE else float(msg.yaw_rate)
    if (yaw is not None and not math.isfinite(yaw)) or (rate is not None and not math.isfinite(rate)):
        return "non-finite yaw"
    return OffboardSetpoint(p, v, a, yaw, rate)


class OffboardService:
    """Setpoints and follow targets from a ground station or an API."""

    def __init__(self, fc: FlightController, address: Address, view: VehicleView, reject: Rejections):
        self.fc = fc
        self.address = address
        self.view = view
        self.reject = reject

    def handlers(self) -> dict[str, Handler]:
        return {"SET_POSITION_TARGET_LOCAL_NED": self.on_set_position_target_local_ned,
                "FOLLOW_TARGET": self.on_follow_target}

    def on_set_position_target_local_ned(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.component(msg):
            return []
        sp = offboard_setpoint(msg, yaw_rad(self.view))
        if isinstance(sp, str):
            self.reject("setpoint", sp)
            return []
        if sp.p_ned_m is not None:
            verdict = self.fc.geofence.check(sp.p_ned_m, self.fc.home_ned_m)
            if verdict is not FenceVerdict.INSIDE:
                self.reject("setpoint", verdict.words)
                return []
        self.fc.set_offboard_setpoint(sp)
        return []

    def on_follow_target(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        v_known = bool(msg.est_capabilities & FOLLOW_TARGET_VEL)  # without the bit vel is unused (may be NaN)
        vals = (msg.lat, msg.lon, msg.alt, *(msg.vel if v_known else ()))
        if not all(math.isfinite(v) for v in vals) or not (-90e7 <= msg.lat <= 90e7 and -180e7 <= msg.lon <= 180e7):
            self.reject("FOLLOW_TARGET", "bad position")
            return []
        if not -ALT_LIMIT_M <= msg.alt <= ALT_LIMIT_M:
            self.reject("FOLLOW_TARGET", "altitude out of range")
            return []
        v = tuple(float(x) for x in msg.vel) if v_known else (0.0, 0.0, 0.0)
        if math.hypot(v[0], v[1]) > MAX_HORIZONTAL_SPEED_M_S or abs(v[2]) > MAX_VERTICAL_SPEED_M_S:
            self.reject("FOLLOW_TARGET", "velocity out of range")
            return []
        p = self.fc.geo_to_ned(msg.lat * 1e-7, msg.lon * 1e-7, msg.alt)
        verdict = self.fc.geofence.check(p, self.fc.home_ned_m)
        if verdict is FenceVerdict.NOT_FINITE or verdict is FenceVerdict.PHYSICAL:  # beyond the fence: followed to it
            self.reject("FOLLOW_TARGET", verdict.words)
            return []
        self.fc.set_external_target(Obstacle(FOLLOW_TARGET_ID, p, v, 0.0), v_known)  # type: ignore[arg-type]
        return []
