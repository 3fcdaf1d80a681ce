"""Telemetry message builders: pure functions of the vehicle state and the controller's status.

`<name>_values(v)` is a hot stream's payload in wire order, packed by FAST_STREAMS[name] without a pymavlink
object (the same bytes as packing `<name>(v)`); `<name>(v)` builds the pymavlink message (None: nothing to
say yet). VALUES and BUILDERS are the tables by message name. No state value can make a builder raise or build a message
that does not pack: a float that has no integer (NaN, Inf) goes through `round_sat` / `trunc_sat` (NaN 0, Inf the
wire range's end), and every integer field is clamped to its wire type's range (`FastFrame.clamp`, `fit`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from fc.contracts.estimator_status import truth_status
from fc.contracts.geometry import euler_from_quat, ned_to_geodetic, rotate_inv
from fc.contracts.hil_codec import FLOAT32_MAX, FastFrame, type_range
from fc.contracts.hil_numbers import HEARTBEAT_MAVLINK_VERSION
from fc.contracts.mav import mav
from fc.contracts.modes import Mode
from fc.contracts.types import LatestSensor, VehicleState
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
from fc.mavlink.standard_modes import current_mode as _current_mode

# reported as PX4 v1.16.0 release (QGC decodes major << 24 | minor << 16 | patch << 8 | type)
FLIGHT_SW_VERSION = (1 << 24) | (16 << 16) | (0 << 8) | mav.FIRMWARE_VERSION_TYPE_OFFICIAL
CAPABILITIES = (mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT | mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mav.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT | mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
                | mav.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED | mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE | mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
UID_QUAD = 0x5155_4144_0000_0000  # AUTOPILOT_VERSION.uid: "QUAD" + the system id
# PROTOCOL_VERSION as PX4's Mavlink::send_protocol_version: MAVLink 2 spoken, 1.0 the least, 2.0 the most (x 100).
# The hashes are "the first 8 bytes of the git hash" of the spec and of the library: pymavlink's definitions carry
# none, so both are zero ("unknown"; PX4 sends a zero spec hash too), never bytes that are not a git hash.
MAVLINK_VERSION_X100 = round(float(mav.WIRE_PROTOCOL_VERSION) * 100)
MAVLINK_MIN_VERSION_X100 = 100
NO_GIT_HASH = (0,) * 8
STATUSTEXT_CHARS = 50
SENSORS_PRESENT = (mav.MAV_SYS_STATUS_SENSOR_3D_GYRO | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                   | mav.MAV_SYS_STATUS_SENSOR_3D_MAG | mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
                   | mav.MAV_SYS_STATUS_SENSOR_GPS | mav.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
                   | mav.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
                   | mav.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | mav.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
                   | mav.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | mav.MAV_SYS_STATUS_PREARM_CHECK)
SENSORS_FROM_SIM = (mav.MAV_SYS_STATUS_SENSOR_3D_GYRO | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                    | mav.MAV_SYS_STATUS_SENSOR_3D_MAG | mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
                    | mav.MAV_SYS_STATUS_SENSOR_GPS)
BATTERY_VOLTAGE_MV = 16000  # SYS_STATUS.voltage_battery: a nominal 4S pack
GPS_EPH_CM, GPS_EPV_CM, GPS_SATELLITES = 70, 100, 10
COG_UNKNOWN = 65535
COG_MIN_SPEED_M_S = 0.2  # below this ground speed the course over ground is unknown
BATTERY_CELLS_MAX = 10  # BATTERY_STATUS.voltages slots
CELL_UNUSED_MV = 65535
BATTERY_TEMPERATURE_CDEGC = 2500
HIGHRES_IMU_FIELDS = 0x1FFF  # HIGHRES_IMU.fields_updated: HIL_SENSOR's bits 0..12 are the same (uint16 on the wire)
ODOMETRY_COVARIANCE_UNKNOWN = (math.nan,) * 21  # first element NaN: unknown (MAVLink ODOMETRY)


class VehicleView:
    """What the builders read: the controller, the home origin, the latest state and sensor sample (the loop
    fills `sensor`), and the link facts."""

    __slots__ = ("battery", "fc", "hil", "home", "missions", "sensor", "sim_link_ok", "state", "sysid")

    def __init__(self, fc: FlightController, home: HomeOrigin, sysid: int, hil: bool, battery: Battery,
                 missions: MissionProtocol):
        self.fc = fc
        self.home = home
        self.sysid = sysid
        self.hil = hil
        self.battery = battery
        self.missions = missions
        self.state: VehicleState | None = None
        self.sensor = LatestSensor()
        self.sim_link_ok = False


ToInt = Callable[[float], int]
_BEYOND = 1 << 64  # +-Inf as an integer: beyond every wire range, so the packer clamps it to the range's end


def round_sat(x: float) -> int:
    """round(x) that never raises: NaN 0, +-Inf +-2^64 (then clamped to the field's range)."""
    if x != x:
        return 0
    if x - x != 0.0:  # +-Inf
        return _BEYOND if x > 0.0 else -_BEYOND
    return round(x)


def trunc_sat(x: float) -> int:
    """int(x) that never raises, as `round_sat`."""
    if x != x:
        return 0
    if x - x != 0.0:
        return _BEYOND if x > 0.0 else -_BEYOND
    return int(x)


def fit(msg: Any) -> Any:
    """`msg` (a pymavlink message) with every field made packable in place: integers clamped to their wire type's
    range (NaN 0), float32 values beyond +-FLOAT32_MAX clamped; for the low-rate messages without a FastFrame."""
    cls = type(msg)
    for name, ftype in zip(cls.fieldnames, cls.fieldtypes, strict=True):
        slot = type_range(ftype)
        x = getattr(msg, name)
        if isinstance(x, (list, tuple)):
            setattr(msg, name, [_fit_value(e, slot, ftype) for e in x])
        elif not isinstance(x, (bytes, str)):
            setattr(msg, name, _fit_value(x, slot, ftype))
    return msg


def _fit_value(x: Any, slot: tuple[int, int] | None, ftype: str) -> Any:
    if slot is None:
        if ftype == "float" and math.isfinite(x) and abs(x) > FLOAT32_MAX:
            return math.copysign(FLOAT32_MAX, x)
        return x
    lo, hi = slot
    if type(x) is not int:
        x = round_sat(x)
    return lo if x < lo else hi if x > hi else x


def boot_ms(v: VehicleView) -> int:
    st = v.state
    return trunc_sat(st.t_s * 1000) & 0xFFFFFFFF if st is not None else 0


def yaw_rad(v: VehicleView) -> float:
    st = v.state
    return euler_from_quat(st.q_wxyz)[2] if st is not None else 0.0


def _i16(x: float, rnd: ToInt = round) -> int:
    return max(-32768, min(32767, rnd(x)))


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


# The hot `*_values` below take the float->int conversions as arguments: the builtins, and on the rare state that
# makes them raise (a NaN or Inf time or position) the same law again with `round_sat` / `trunc_sat`.
_UNCONVERTIBLE = (ValueError, OverflowError)


def attitude_values(v: VehicleView, trunc: ToInt = int) -> tuple[Any, ...]:
    st = v.state
    assert st is not None
    phi, theta, psi = euler_from_quat(st.q_wxyz)
    p, q, r = st.w_frd_rad_s
    try:
        return trunc(st.t_s * 1000) & 0xFFFFFFFF, phi, theta, psi, p, q, r  # boot_ms(v), inlined (hot)
    except _UNCONVERTIBLE:
        return attitude_values(v, trunc_sat)


def attitude(v: VehicleView) -> Any:
    return mav.MAVLink_attitude_message(*FAST_STREAMS["ATTITUDE"].checked(attitude_values(v)))


def attitude_quaternion_values(v: VehicleView, trunc: ToInt = int) -> tuple[Any, ...]:
    st = v.state
    assert st is not None
    w, x, y, z = st.q_wxyz
    p, q, r = st.w_frd_rad_s
    try:
        return trunc(st.t_s * 1000) & 0xFFFFFFFF, w, x, y, z, p, q, r, 0.0, 0.0, 0.0, 0.0
    except _UNCONVERTIBLE:
        return attitude_quaternion_values(v, trunc_sat)


def attitude_quaternion(v: VehicleView) -> Any:
    vals = FAST_STREAMS["ATTITUDE_QUATERNION"].checked(attitude_quaternion_values(v))
    return mav.MAVLink_attitude_quaternion_message(*vals[:8], list(vals[8:]))


def local_position_ned_values(v: VehicleView, trunc: ToInt = int) -> tuple[Any, ...] | None:
    """None while the estimator's local position is not valid (PX4 sends it only with xy and v_xy valid)."""
    st = v.state
    assert st is not None
    if not v.fc.health.local_position_flags_ok:
        return None
    try:
        return trunc(st.t_s * 1000) & 0xFFFFFFFF, *st.p_ned_m, *st.v_ned_m_s
    except _UNCONVERTIBLE:
        return local_position_ned_values(v, trunc_sat)


def local_position_ned(v: VehicleView) -> Any | None:
    vals = local_position_ned_values(v)
    return mav.MAVLink_local_position_ned_message(*FAST_STREAMS["LOCAL_POSITION_NED"].checked(vals)) \
        if vals is not None else None


def global_position_int_values(v: VehicleView, rnd: ToInt = round, trunc: ToInt = int) -> tuple[Any, ...] | None:
    """None while the estimator's global position is not valid (PX4 publishes no global position then)."""
    st = v.state
    assert st is not None
    if not v.fc.health.global_position_flags_ok:
        return None
    h = v.home
    lat, lon, alt = ned_to_geodetic(st.p_ned_m, h.lat_deg, h.lon_deg, h.alt_m)
    home = v.fc.home_ned_m or (0.0, 0.0, 0.0)
    rel = home[2] - st.p_ned_m[2]
    _, _, psi = euler_from_quat(st.q_wxyz)
    vel = st.v_ned_m_s
    try:
        hdg = rnd(math.degrees(psi) % 360.0 * 100) % 36000
        return (trunc(st.t_s * 1000) & 0xFFFFFFFF, rnd(lat * 1e7), rnd(lon * 1e7), rnd(alt * 1000),
                rnd(rel * 1000), _i16(vel[0] * 100, rnd), _i16(vel[1] * 100, rnd), _i16(vel[2] * 100, rnd), hdg)
    except _UNCONVERTIBLE:
        return global_position_int_values(v, round_sat, trunc_sat)


def global_position_int(v: VehicleView) -> Any | None:
    vals = global_position_int_values(v)
    return mav.MAVLink_global_position_int_message(*FAST_STREAMS["GLOBAL_POSITION_INT"].checked(vals)) \
        if vals is not None else None


def extended_sys_state_values(v: VehicleView) -> tuple[Any, ...]:
    return 0, int(v.fc.landed_state())


def extended_sys_state(v: VehicleView) -> Any:
    return mav.MAVLink_extended_sys_state_message(*extended_sys_state_values(v))


def sys_status_values(v: VehicleView) -> tuple[Any, ...]:
    """The sensors' health is the estimator's verdict (fc.flight.estimator_health): an unhealthy sensor's bit is
    cleared, and the GPS bit while the global position is not valid (MAVSDK's is_global_position_ok and
    is_local_position_ok read it); without the sim link no sensor is healthy; PREARM_CHECK is the pre-arm check."""
    present = SENSORS_PRESENT
    fc = v.fc
    health = present if (v.sim_link_ok and fc.prearm_ok()) else present & ~mav.MAV_SYS_STATUS_PREARM_CHECK
    if not v.sim_link_ok:
        health &= ~SENSORS_FROM_SIM
    est = fc.health
    health &= ~est.unhealthy_bits()
    if not est.global_position_valid:
        health &= ~mav.MAV_SYS_STATUS_SENSOR_GPS
    # wire order: present, enabled, health, load, voltage [mV], current, drop rate, 5 error counters,
    # battery remaining, the three extended masks
    return present, present, health, 0, BATTERY_VOLTAGE_MV, -1, 0, 0, 0, 0, 0, 0, -1, 0, 0, 0


def sys_status(v: VehicleView) -> Any:
    vals = FAST_STREAMS["SYS_STATUS"].checked(sys_status_values(v))
    return mav.MAVLink_sys_status_message(*vals[:6], vals[12], *vals[6:12], *vals[13:])


def estimator_status(v: VehicleView) -> Any | None:
    """ESTIMATOR_STATUS from the estimator's latest status: flags, test ratios, 1-sigma accuracies; time_usec the
    latest state's (the status's own before a state). No status reported but a state: the truth's; neither: None."""
    st = v.fc.health.status
    state = v.state
    if st is None:
        if state is None:
            return None
        st = truth_status(state.t_s)
    t_s = state.t_s if state is not None else st.t_s
    return fit(mav.MAVLink_estimator_status_message(trunc_sat(t_s * 1e6), st.flags, st.vel_ratio, st.pos_horiz_ratio,
                                                    st.pos_vert_ratio, st.mag_ratio, 0.0, 0.0,
                                                    st.pos_horiz_accuracy_m, st.pos_vert_accuracy_m))


def home_position(v: VehicleView) -> Any | None:
    home = v.fc.home_ned_m
    if home is None:
        return None
    h = v.home
    lat, lon, alt = ned_to_geodetic(home, h.lat_deg, h.lon_deg, h.alt_m)
    return fit(mav.MAVLink_home_position_message(round_sat(lat * 1e7), round_sat(lon * 1e7), round_sat(alt * 1000),
                                                 home[0], home[1], home[2], [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0))


def autopilot_version(v: VehicleView) -> Any:
    return mav.MAVLink_autopilot_version_message(CAPABILITIES, FLIGHT_SW_VERSION, 0, 0, 0, [0] * 8, [0] * 8,
                                                 [0] * 8, 0, 0, UID_QUAD | v.sysid, [0] * 18)


def protocol_version(v: VehicleView) -> Any:
    return mav.MAVLink_protocol_version_message(MAVLINK_VERSION_X100, MAVLINK_MIN_VERSION_X100, MAVLINK_VERSION_X100,
                                                NO_GIT_HASH, NO_GIT_HASH)


def gps_raw_int_values(v: VehicleView, rnd: ToInt = round, trunc: ToInt = int) -> tuple[Any, ...] | None:
    """None while the estimator has no GPS data (a timeout): PX4 sends GPS_RAW_INT only on a new GPS sample."""
    st = v.state
    assert st is not None
    if v.fc.health.gps_timed_out:
        return None
    h = v.home
    lat, lon, alt = ned_to_geodetic(st.p_ned_m, h.lat_deg, h.lon_deg, h.alt_m)
    vel = st.v_ned_m_s
    gs = math.hypot(vel[0], vel[1])
    try:
        cog = rnd(math.degrees(math.atan2(vel[1], vel[0])) % 360.0 * 100) % 36000 if gs > COG_MIN_SPEED_M_S \
            else COG_UNKNOWN
        # wire order: time, lat, lon, alt, eph, epv, vel, cog, fix type, satellites, 6 extensions
        return (trunc(st.t_s * 1e6), rnd(lat * 1e7), rnd(lon * 1e7), rnd(alt * 1000), GPS_EPH_CM, GPS_EPV_CM,
                rnd(gs * 100), cog, mav.GPS_FIX_TYPE_3D_FIX, GPS_SATELLITES, 0, 0, 0, 0, 0, 0)
    except _UNCONVERTIBLE:
        return gps_raw_int_values(v, round_sat, trunc_sat)


def gps_raw_int(v: VehicleView) -> Any | None:
    raw = gps_raw_int_values(v)
    if raw is None:
        return None
    vals = FAST_STREAMS["GPS_RAW_INT"].checked(raw)
    return mav.MAVLink_gps_raw_int_message(vals[0], vals[8], *vals[1:8], *vals[9:])


def altitude_values(v: VehicleView, trunc: ToInt = int) -> tuple[Any, ...]:
    st = v.state
    assert st is not None
    home = v.fc.home_ned_m or (0.0, 0.0, 0.0)
    amsl = v.home.alt_m - st.p_ned_m[2]
    rel = home[2] - st.p_ned_m[2]
    try:
        return trunc(st.t_s * 1e6), amsl, amsl, -st.p_ned_m[2], rel, float("nan"), -st.p_ned_m[2]
    except _UNCONVERTIBLE:
        return altitude_values(v, trunc_sat)


def altitude(v: VehicleView) -> Any:
    return mav.MAVLink_altitude_message(*FAST_STREAMS["ALTITUDE"].checked(altitude_values(v)))


def vfr_hud_values(v: VehicleView, rnd: ToInt = round) -> tuple[Any, ...]:
    st = v.state
    assert st is not None
    vel = st.v_ned_m_s
    gs = math.hypot(vel[0], vel[1])
    fc = v.fc
    cs = fc.cascade.last_status
    try:
        hdg = rnd(math.degrees(yaw_rad(v)) % 360.0) % 360
        thr = rnd(100 * min(1.0, cs.u[0] / fc.cfg.model.u1_max_n)) if cs and fc.armed else 0
    except _UNCONVERTIBLE:
        return vfr_hud_values(v, round_sat)
    return gs, gs, v.home.alt_m - st.p_ned_m[2], -vel[2], hdg, thr  # wire order


def vfr_hud(v: VehicleView) -> Any:
    vals = FAST_STREAMS["VFR_HUD"].checked(vfr_hud_values(v))
    return mav.MAVLink_vfr_hud_message(vals[0], vals[1], vals[4], vals[5], vals[2], vals[3])


def battery_status(v: VehicleView) -> Any:
    b = v.battery
    mv = trunc_sat(b.voltage_v * 1000 / b.cells)
    cells = [mv] * b.cells + [CELL_UNUSED_MV] * (BATTERY_CELLS_MAX - b.cells)
    return fit(mav.MAVLink_battery_status_message(0, mav.MAV_BATTERY_FUNCTION_ALL, mav.MAV_BATTERY_TYPE_LION,
                                                  BATTERY_TEMPERATURE_CDEGC, cells, trunc_sat(b.current_a * 100),
                                                  trunc_sat(b.consumed_mah), -1, round_sat(100 * b.remaining)))


def highres_imu_values(v: VehicleView) -> tuple[Any, ...] | None:
    """HIL_SENSOR's sample as it came (same units: m/s^2, rad/s, G, hPa, m, degC), None before the first one."""
    f = v.sensor.fields
    if f is None:
        return None
    return (*f[:14], f[14] & HIGHRES_IMU_FIELDS, 0)  # wire order: time_usec, 13 floats, fields_updated, id


def highres_imu(v: VehicleView) -> Any | None:
    vals = highres_imu_values(v)
    return mav.MAVLink_highres_imu_message(*FAST_STREAMS["HIGHRES_IMU"].checked(vals)) if vals is not None else None


def scaled_pressure_values(v: VehicleView, rnd: ToInt = round) -> tuple[Any, ...] | None:
    """The barometer of the latest HIL_SENSOR: press_abs, press_diff hPa, temperature cdegC; None before the first
    one."""
    f = v.sensor.fields
    if f is None:
        return None
    try:
        return (f[0] // 1000) & 0xFFFFFFFF, f[10], f[11], rnd(f[13] * 100), 0  # wire order; time_usec is an int
    except _UNCONVERTIBLE:
        return scaled_pressure_values(v, round_sat)


def scaled_pressure(v: VehicleView) -> Any | None:
    vals = scaled_pressure_values(v)
    return mav.MAVLink_scaled_pressure_message(*FAST_STREAMS["SCALED_PRESSURE"].checked(vals)) \
        if vals is not None else None


def odometry_values(v: VehicleView, trunc: ToInt = int) -> tuple[Any, ...]:
    """The state as PX4 sends it: position LOCAL_NED, attitude, velocity and rates in BODY_FRD, covariances
    unknown (NaN)."""
    st = v.state
    assert st is not None
    q = st.q_wxyz
    vb = rotate_inv(q, st.v_ned_m_s)
    try:
        t = trunc(st.t_s * 1e6)
    except _UNCONVERTIBLE:
        return odometry_values(v, trunc_sat)
    # wire order: time, x y z, q[4], vx vy vz, rates, pose and velocity covariance [21] each, frame_id,
    # child_frame_id, reset_counter, estimator_type, quality (0: unknown)
    return (t, *st.p_ned_m, *q, *vb, *st.w_frd_rad_s, *ODOMETRY_COVARIANCE_UNKNOWN, *ODOMETRY_COVARIANCE_UNKNOWN,
            mav.MAV_FRAME_LOCAL_NED, mav.MAV_FRAME_BODY_FRD, 0, mav.MAV_ESTIMATOR_TYPE_NAIVE, 0)


def odometry(v: VehicleView) -> Any:
    vals = FAST_STREAMS["ODOMETRY"].checked(odometry_values(v))
    return mav.MAVLink_odometry_message(vals[0], vals[56], vals[57], *vals[1:4], list(vals[4:8]), *vals[8:14],
                                        list(vals[14:35]), list(vals[35:56]), vals[58], vals[59], vals[60])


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


def current_mode(v: VehicleView) -> Any:
    return _current_mode(v.fc)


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
    "PROTOCOL_VERSION": protocol_version,
    "HIGHRES_IMU": highres_imu,
    "SCALED_PRESSURE": scaled_pressure,
    "ODOMETRY": odometry,
    "CURRENT_MODE": current_mode,
    "ESTIMATOR_STATUS": estimator_status,
}
# The hot streams: payload in wire order, packed by FAST_STREAMS (byte-identical to pymavlink).
VALUES: dict[str, Callable[[VehicleView], tuple[Any, ...] | None]] = {  # None: nothing to say yet
    "ATTITUDE": attitude_values,
    "ATTITUDE_QUATERNION": attitude_quaternion_values,
    "LOCAL_POSITION_NED": local_position_ned_values,
    "GLOBAL_POSITION_INT": global_position_int_values,
    "ALTITUDE": altitude_values,
    "SYS_STATUS": sys_status_values,
    "EXTENDED_SYS_STATE": extended_sys_state_values,
    "GPS_RAW_INT": gps_raw_int_values,
    "VFR_HUD": vfr_hud_values,
    "HIGHRES_IMU": highres_imu_values,
    "ODOMETRY": odometry_values,
    "SCALED_PRESSURE": scaled_pressure_values,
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
    "HIGHRES_IMU": FastFrame(mav.MAVLink_highres_imu_message),
    "ODOMETRY": FastFrame(mav.MAVLink_odometry_message),
    "SCALED_PRESSURE": FastFrame(mav.MAVLink_scaled_pressure_message),
}
