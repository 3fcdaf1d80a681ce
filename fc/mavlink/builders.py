"""Telemetry message builders: pure functions of the vehicle state and the controller's status.

`<name>_values(v)` is a hot stream's payload in wire order, packed by FAST_STREAMS[name] without a pymavlink
object (the same bytes as packing `<name>(v)`); `<name>(v)` builds the pymavlink message (None: nothing to
say yet). VALUES and BUILDERS are the tables by message name.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from fc.contracts.geometry import euler_from_quat, ned_to_geodetic
from fc.contracts.hil_codec import FastFrame
from fc.contracts.hil_numbers import HEARTBEAT_MAVLINK_VERSION
from fc.contracts.mav import mav
from fc.contracts.modes import Mode
from fc.contracts.types import VehicleState
from fc.estimation.estimator import HomeOrigin
from fc.flight.battery import Battery
from fc.flight.controller import FlightController
from fc.mavlink.mission_protocol import (
    MissionProtocol,
    OutAck,
    OutCount,
    OutCurrent,
    OutItem,
    OutItemReached,
    OutRequestInt,
)

# reported as PX4 v1.16.0 release (QGC decodes major << 24 | minor << 16 | patch << 8 | type)
FLIGHT_SW_VERSION = (1 << 24) | (16 << 16) | (0 << 8) | mav.FIRMWARE_VERSION_TYPE_OFFICIAL
CAPABILITIES = (mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT | mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mav.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT | mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
                | mav.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED | mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE | mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
UID_QUAD = 0x5155_4144_0000_0000  # AUTOPILOT_VERSION.uid: "QUAD" + the system id
STATUSTEXT_CHARS = 50
SENSORS_PRESENT = (mav.MAV_SYS_STATUS_SENSOR_3D_GYRO | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                   | mav.MAV_SYS_STATUS_SENSOR_3D_MAG | mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
                   | mav.MAV_SYS_STATUS_SENSOR_GPS | mav.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
                   | mav.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
                   | mav.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | mav.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
                   | mav.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | mav.MAV_SYS_STATUS_PREARM_CHECK)
SENSORS_FROM_SIM = (mav.MAV_SYS_STATUS_SENSOR_3D_GYRO | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                    | mav.MAV_SYS_STATUS_SENSOR_GPS)
BATTERY_VOLTAGE_MV = 16000  # SYS_STATUS.voltage_battery: a nominal 4S pack
GPS_EPH_CM, GPS_EPV_CM, GPS_SATELLITES = 70, 100, 10
COG_UNKNOWN = 65535
COG_MIN_SPEED_M_S = 0.2  # below this ground speed the course over ground is unknown
BATTERY_CELLS_MAX = 10  # BATTERY_STATUS.voltages slots
CELL_UNUSED_MV = 65535
BATTERY_TEMPERATURE_CDEGC = 2500


class VehicleView:
    """What the builders read: the controller, the home origin, the latest state and the link facts."""

    __slots__ = ("battery", "fc", "hil", "home", "missions", "sim_link_ok", "state", "sysid")

    def __init__(self, fc: FlightController, home: HomeOrigin, sysid: int, hil: bool, battery: Battery,
                 missions: MissionProtocol):
        self.fc = fc
        self.home = home
        self.sysid = sysid
        self.hil = hil
        self.battery = battery
        self.missions = missions
        self.state: VehicleState | None = None
        self.sim_link_ok = False


def boot_ms(v: VehicleView) -> int:
    st = v.state
    return int(st.t_s * 1000) & 0xFFFFFFFF if st is not None else 0


def yaw_rad(v: VehicleView) -> float:
    st = v.state
    return euler_from_quat(st.q_wxyz)[2] if st is not None else 0.0


def _i16(x: float) -> int:
    return max(-32768, min(32767, round(x)))


def heartbeat(v: VehicleView) -> Any:
    fc = v.fc
    base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if fc.armed:
        base |= mav.MAV_MODE_FLAG_SAFETY_ARMED
    if v.hil:
        base |= mav.MAV_MODE_FLAG_HIL_ENABLED
    base |= mav.MAV_MODE_FLAG_STABILIZE_ENABLED
    if fc.mode is not Mode.POSCTL:
        base |= mav.MAV_MODE_FLAG_AUTO_ENABLED | mav.MAV_MODE_FLAG_GUIDED_ENABLED
    status = mav.MAV_STATE_ACTIVE if fc.armed else mav.MAV_STATE_STANDBY
    if fc.armed and (not v.sim_link_ok or fc.failsafe is not None):
        status = mav.MAV_STATE_CRITICAL
    return mav.MAVLink_heartbeat_message(mav.MAV_TYPE_QUADROTOR, mav.MAV_AUTOPILOT_PX4, base, fc.mode.custom_mode,
                                         status, HEARTBEAT_MAVLINK_VERSION)


def statustext(severity: int, text: str, last_id: int) -> tuple[list[Any], int]:
    """STATUSTEXT of `text`, and the chunk id now last used. Over 50 bytes it goes as MAVLink 2 chunks of the
    id after `last_id` (1..65535), chunk_seq 0, 1, ..., the last one shorter (maybe empty: it ends the text)."""
    data = text.encode("utf-8", "replace")
    if len(data) <= STATUSTEXT_CHARS:
        return [mav.MAVLink_statustext_message(severity, data)], last_id
    text_id = last_id % 65535 + 1
    n = len(data) // STATUSTEXT_CHARS + 1
    return [mav.MAVLink_statustext_message(severity, data[i * STATUSTEXT_CHARS:(i + 1) * STATUSTEXT_CHARS],
                                           text_id, i) for i in range(n)], text_id


def attitude_values(v: VehicleView) -> tuple[Any, ...]:
    st = v.state
    assert st is not None
    phi, theta, psi = euler_from_quat(st.q_wxyz)
    p, q, r = st.w_frd_rad_s
    return int(st.t_s * 1000) & 0xFFFFFFFF, phi, theta, psi, p, q, r  # boot_ms(v), inlined (hot)


def attitude(v: VehicleView) -> Any:
    return mav.MAVLink_attitude_message(*attitude_values(v))


def attitude_quaternion_values(v: VehicleView) -> tuple[Any, ...]:
    st = v.state
    assert st is not None
    w, x, y, z = st.q_wxyz
    p, q, r = st.w_frd_rad_s
    return int(st.t_s * 1000) & 0xFFFFFFFF, w, x, y, z, p, q, r, 0.0, 0.0, 0.0, 0.0


def attitude_quaternion(v: VehicleView) -> Any:
    vals = attitude_quaternion_values(v)
    return mav.MAVLink_attitude_quaternion_message(*vals[:8], list(vals[8:]))


def local_position_ned_values(v: VehicleView) -> tuple[Any, ...]:
    st = v.state
    assert st is not None
    return int(st.t_s * 1000) & 0xFFFFFFFF, *st.p_ned_m, *st.v_ned_m_s


def local_position_ned(v: VehicleView) -> Any:
    return mav.MAVLink_local_position_ned_message(*local_position_ned_values(v))


def global_position_int_values(v: VehicleView) -> tuple[Any, ...]:
    st = v.state
    assert st is not None
    h = v.home
    lat, lon, alt = ned_to_geodetic(st.p_ned_m, h.lat_deg, h.lon_deg, h.alt_m)
    home = v.fc.home_ned_m or (0.0, 0.0, 0.0)
    rel = home[2] - st.p_ned_m[2]
    _, _, psi = euler_from_quat(st.q_wxyz)
    hdg = round(math.degrees(psi) % 360.0 * 100) % 36000
    vel = st.v_ned_m_s
    return (int(st.t_s * 1000) & 0xFFFFFFFF, round(lat * 1e7), round(lon * 1e7), round(alt * 1000),
            round(rel * 1000), _i16(vel[0] * 100), _i16(vel[1] * 100), _i16(vel[2] * 100), hdg)


def global_position_int(v: VehicleView) -> Any:
    return mav.MAVLink_global_position_int_message(*global_position_int_values(v))


def extended_sys_state_values(v: VehicleView) -> tuple[Any, ...]:
    return 0, int(v.fc.landed_state())


def extended_sys_state(v: VehicleView) -> Any:
    return mav.MAVLink_extended_sys_state_message(*extended_sys_state_values(v))


def sys_status_values(v: VehicleView) -> tuple[Any, ...]:
    present = SENSORS_PRESENT
    health = present if (v.sim_link_ok and v.fc.prearm_ok()) else present & ~mav.MAV_SYS_STATUS_PREARM_CHECK
    if not v.sim_link_ok:
        health &= ~SENSORS_FROM_SIM
    # wire order: present, enabled, health, load, voltage [mV], current, drop rate, 5 error counters,
    # battery remaining, the three extended masks
    return present, present, health, 0, BATTERY_VOLTAGE_MV, -1, 0, 0, 0, 0, 0, 0, -1, 0, 0, 0


def sys_status(v: VehicleView) -> Any:
    vals = sys_status_values(v)
    return mav.MAVLink_sys_status_message(*vals[:6], vals[12], *vals[6:12], *vals[13:])


def home_position(v: VehicleView) -> Any | None:
    home = v.fc.home_ned_m
    if home is None:
        return None
    h = v.home
    lat, lon, alt = ned_to_geodetic(home, h.lat_deg, h.lon_deg, h.alt_m)
    return mav.MAVLink_home_position_message(round(lat * 1e7), round(lon * 1e7), round(alt * 1000),
                                             home[0], home[1], home[2], [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0)


def autopilot_version(v: VehicleView) -> Any:
    return mav.MAVLink_autopilot_version_message(CAPABILITIES, FLIGHT_SW_VERSION, 0, 0, 0, [0] * 8, [0] * 8,
                                                 [0] * 8, 0, 0, UID_QUAD | v.sysid, [0] * 18)


def gps_raw_int_values(v: VehicleView) -> tuple[Any, ...]:
    st = v.state
    assert st is not None
    h = v.home
    lat, lon, alt = ned_to_geodetic(st.p_ned_m, h.lat_deg, h.lon_deg, h.alt_m)
    vel = st.v_ned_m_s
    gs = math.hypot(vel[0], vel[1])
    cog = round(math.degrees(math.atan2(vel[1], vel[0])) % 360.0 * 100) % 36000 if gs > COG_MIN_SPEED_M_S \
        else COG_UNKNOWN
    # wire order: time, lat, lon, alt, eph, epv, vel, cog, fix type, satellites, 6 extensions
    return (int(st.t_s * 1e6), round(lat * 1e7), round(lon * 1e7), round(alt * 1000), GPS_EPH_CM, GPS_EPV_CM,
            round(gs * 100), cog, mav.GPS_FIX_TYPE_3D_FIX, GPS_SATELLITES, 0, 0, 0, 0, 0, 0)


def gps_raw_int(v: VehicleView) -> Any:
    vals = gps_raw_int_values(v)
    return mav.MAVLink_gps_raw_int_message(vals[0], vals[8], *vals[1:8], *vals[9:])


def altitude_values(v: VehicleView) -> tuple[Any, ...]:
    st = v.state
    assert st is not None
    home = v.fc.home_ned_m or (0.0, 0.0, 0.0)
    amsl = v.home.alt_m - st.p_ned_m[2]
    rel = home[2] - st.p_ned_m[2]
    return int(st.t_s * 1e6), amsl, amsl, -st.p_ned_m[2], rel, float("nan"), -st.p_ned_m[2]


def altitude(v: VehicleView) -> Any:
    return mav.MAVLink_altitude_message(*altitude_values(v))


def vfr_hud_values(v: VehicleView) -> tuple[Any, ...]:
    st = v.state
    assert st is not None
    vel = st.v_ned_m_s
    gs = math.hypot(vel[0], vel[1])
    hdg = round(math.degrees(yaw_rad(v)) % 360.0) % 360
    fc = v.fc
    cs = fc.cascade.last_status
    thr = round(100 * min(1.0, cs.u[0] / fc.cfg.model.u1_max_n)) if cs and fc.armed else 0
    return gs, gs, v.home.alt_m - st.p_ned_m[2], -vel[2], hdg, thr  # wire order


def vfr_hud(v: VehicleView) -> Any:
    vals = vfr_hud_values(v)
    return mav.MAVLink_vfr_hud_message(vals[0], vals[1], vals[4], vals[5], vals[2], vals[3])


def battery_status(v: VehicleView) -> Any:
    b = v.battery
    mv = int(b.voltage_v * 1000 / b.cells)
    cells = [mv] * b.cells + [CELL_UNUSED_MV] * (BATTERY_CELLS_MAX - b.cells)
    return mav.MAVLink_battery_status_message(0, mav.MAV_BATTERY_FUNCTION_ALL, mav.MAV_BATTERY_TYPE_LION,
                                              BATTERY_TEMPERATURE_CDEGC, cells, int(b.current_a * 100),
                                              int(b.consumed_mah), -1, round(100 * b.remaining))


def mission_message(o: Any) -> Any | None:
    """The pymavlink message of a mission-protocol output (None for its STATUSTEXT, which goes to the events)."""
    if isinstance(o, OutRequestInt):
        return mav.MAVLink_mission_request_int_message(o.target_system, o.target_component, o.seq, o.mission_type)
    if isinstance(o, OutCount):
        return mav.MAVLink_mission_count_message(o.target_system, o.target_component, o.count, o.mission_type)
    if isinstance(o, OutItem):
        return mav.MAVLink_mission_item_int_message(o.target_system, o.target_component, **o.item.to_fields())
    if isinstance(o, OutAck):
        return mav.MAVLink_mission_ack_message(o.target_system, o.target_component, int(o.type), o.mission_type)
    if isinstance(o, OutCurrent):
        return mav.MAVLink_mission_current_message(o.seq, o.total, int(o.mission_state), o.mission_mode)
    if isinstance(o, OutItemReached):
        return mav.MAVLink_mission_item_reached_message(o.seq)
    return None


def mission_current(v: VehicleView) -> Any:
    return mission_message(v.missions.current_message())


Builder = Callable[[VehicleView], Any]
# Every message a stream or REQUEST_MESSAGE can produce.
BUILDERS: dict[str, Builder] = {
    "SYS_STATUS": sys_status,
    "ATTITUDE": attitude,
    "ATTITUDE_QUATERNION": attitude_quaternion,
    "LOCAL_POSITION_NED": local_position_ned,
    "GLOBAL_POSITION_INT": global_position_int,
    "EXTENDED_SYS_STATE": extended_sys_state,
    "HOME_POSITION": home_position,
    "GPS_RAW_INT": gps_raw_int,
    "ALTITUDE": altitude,
    "VFR_HUD": vfr_hud,
    "BATTERY_STATUS": battery_status,
    "MISSION_CURRENT": mission_current,
    "AUTOPILOT_VERSION": autopilot_version,
}
# The hot streams: payload in wire order, packed by FAST_STREAMS (byte-identical to pymavlink).
VALUES: dict[str, Callable[[VehicleView], tuple[Any, ...]]] = {
    "ATTITUDE": attitude_values,
    "ATTITUDE_QUATERNION": attitude_quaternion_values,
    "LOCAL_POSITION_NED": local_position_ned_values,
    "GLOBAL_POSITION_INT": global_position_int_values,
    "ALTITUDE": altitude_values,
    "SYS_STATUS": sys_status_values,
    "EXTENDED_SYS_STATE": extended_sys_state_values,
    "GPS_RAW_INT": gps_raw_int_values,
    "VFR_HUD": vfr_hud_values,
}
FAST_STREAMS: dict[str, FastFrame] = {
    "ATTITUDE": FastFrame(mav.MAVLink_attitude_message),
    "ATTITUDE_QUATERNION": FastFrame(mav.MAVLink_attitude_quaternion_message),
    "LOCAL_POSITION_NED": FastFrame(mav.MAVLink_local_position_ned_message),
    "GLOBAL_POSITION_INT": FastFrame(mav.MAVLink_global_position_int_message),
    "ALTITUDE": FastFrame(mav.MAVLink_altitude_message),
    "SYS_STATUS": FastFrame(mav.MAVLink_sys_status_message),
    "EXTENDED_SYS_STATE": FastFrame(mav.MAVLink_extended_sys_state_message),
    "GPS_RAW_INT": FastFrame(mav.MAVLink_gps_raw_int_message),
    "VFR_HUD": FastFrame(mav.MAVLink_vfr_hud_message),
}
