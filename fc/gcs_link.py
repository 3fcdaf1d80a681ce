"""Ground-station and API links of the fc: PX4-like MAVLink over UDP, and the .tlog of both. I/O shell.

Each link binds a local UDP port and sends to a remote one on 127.0.0.1 (GCS: 18570+i -> 14550, normal
rates; API: 14580+i -> 14540+i, onboard rates), learning the peer's address from what it receives, as
PX4 does. `GcsServer` answers both: HEARTBEAT at 1 Hz of WALL time (even in lockstep), one COMMAND_ACK
per COMMAND_LONG / COMMAND_INT addressed to us, telemetry streams on the fc's (sim) clock, STATUSTEXT for
the controller's events. Every frame in and out goes to the .tlog, flushed per record.
"""

from __future__ import annotations

import logging
import math
import os
import socket
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink2

from fc.controller import FlightController
from fc.estimator import HomeOrigin
from fc.geometry import euler_from_quat, geodetic_to_ned, ned_to_geodetic
from fc.mav_commands import translate
from fc.modes import CommandResult, LandedState, Mode
from fc.types import VehicleState

log = logging.getLogger(__name__)

M = mavlink2
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_AUTO_ENABLED = 4
MAV_MODE_FLAG_GUIDED_ENABLED = 8
MAV_MODE_FLAG_STABILIZE_ENABLED = 16
MAV_MODE_FLAG_HIL_ENABLED = 32
MAV_MODE_FLAG_SAFETY_ARMED = 128


class TlogWriter:
    """MAVLink telemetry log: per record an 8-byte big-endian UNIX time in us, then the raw frame."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(self.path, "ab", buffering=0)

    def write(self, frame: bytes) -> None:
        self._f.write(struct.pack(">Q", int(time.time() * 1e6)) + frame)

    def close(self) -> None:
        self._f.close()


class MavUdpLink:
    """One UDP MAVLink 2 endpoint: bind locally, send to the learned peer, parse robustly."""

    def __init__(self, name: str, bind: tuple[str, int], remote: tuple[str, int], sysid: int, compid: int = 1,
                 tlog: TlogWriter | None = None, onboard: bool = False):
        self.name = name
        self.onboard = onboard
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(bind)
        self.sock.setblocking(False)
        self.peer = remote
        self.peer_learned = False
        self.mav = M.MAVLink(None, sysid, compid)
        self.mav.robust_parsing = True
        self.tlog = tlog
        self.drops: dict[str, int] = {"bad_data": 0, "unknown": 0, "mavlink1": 0}
        self.rx = 0

    def fileno(self) -> int:
        return self.sock.fileno()

    def recv(self) -> list[Any]:
        """Every message waiting on the socket (bad frames dropped and counted)."""
        out: list[Any] = []
        while True:
            try:
                data, addr = self.sock.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                return out
            except OSError as exc:  # e.g. ICMP port unreachable surfacing on Linux
                log.debug("%s: recv error %s", self.name, exc)
                return out
            if addr != self.peer:
                self.peer = addr
                self.peer_learned = True
            if self.tlog is not None:
                self.tlog.write(data)
            try:
                msgs = self.mav.parse_buffer(data) or []
            except Exception:
                self.drops["bad_data"] += 1
                continue
            for m in msgs:
                t = m.get_type()
                if t == "BAD_DATA":
                    self.drops["bad_data"] += 1
                elif t.startswith("UNKNOWN"):
                    self.drops["unknown"] += 1
                elif m.get_header().mlen and getattr(m, "_mavlink_version", 2) == 1:
                    self.drops["mavlink1"] += 1
                else:
                    self.rx += 1
                    out.append(m)

    def send(self, msg: Any) -> None:
        buf = msg.pack(self.mav)
        try:
            self.sock.sendto(buf, self.peer)
        except OSError as exc:
            log.debug("%s: send error %s", self.name, exc)
        if self.tlog is not None:
            self.tlog.write(buf)

    def close(self) -> None:
        self.sock.close()


@dataclass
class Stream:
    """One periodic telemetry message on one link."""

    name: str
    interval_s: float
    build: Callable[[], Any | None]
    due_s: float = 0.0


# Default stream rates [Hz] per link kind, from PX4's mavlink_main.cpp (normal, onboard).
DEFAULT_RATES: dict[str, tuple[float, float]] = {
    "SYS_STATUS": (1.0, 5.0),
    "ATTITUDE": (15.0, 100.0),
    "ATTITUDE_QUATERNION": (10.0, 50.0),
    "LOCAL_POSITION_NED": (30.0, 30.0),
    "GLOBAL_POSITION_INT": (5.0, 50.0),
    "EXTENDED_SYS_STATE": (1.0, 5.0),
    "HOME_POSITION": (0.5, 0.5),
}


STATE_FREE = frozenset({"SYS_STATUS", "EXTENDED_SYS_STATE", "HOME_POSITION"})


@dataclass
class LinkState:
    """Per-link stream table."""

    link: MavUdpLink
    streams: dict[str, Stream] = field(default_factory=dict)


class GcsServer:
    """PX4-compatible ground-station surface over one or more MAVLink links."""

    def __init__(self, fc: FlightController, links: list[MavUdpLink], home: HomeOrigin, sysid: int,
                 compid: int = 1, hil: bool = True):
        self.fc = fc
        self.home = home
        self.sysid = sysid
        self.compid = compid
        self.hil = hil
        self.links = [LinkState(link) for link in links]
        self._hb_due = 0.0
        self._t0_wall = time.monotonic()
        self.sim_link_ok = False
        self._state: VehicleState | None = None
        for ls in self.links:
            for name, (normal, onboard) in DEFAULT_RATES.items():
                hz = onboard if ls.link.onboard else normal
                ls.streams[name] = Stream(name, 1.0 / hz, getattr(self, f"_msg_{name.lower()}"))

    # ------------------------------------------------------------------ input
    def fds(self) -> list[int]:
        return [ls.link.fileno() for ls in self.links]

    def poll(self) -> None:
        """Read and answer everything waiting on every link."""
        for ls in self.links:
            for msg in ls.link.recv():
                self.handle(ls, msg)

    def handle(self, ls: LinkState, msg: Any) -> None:
        t = msg.get_type()
        if t in ("COMMAND_LONG", "COMMAND_INT"):
            self._command(ls, msg, t == "COMMAND_INT")

    def _addressed_to_us(self, msg: Any) -> bool:
        return msg.target_system in (0, self.sysid) and msg.target_component in (0, self.compid)

    def _command(self, ls: LinkState, msg: Any, is_int: bool) -> None:
        if not self._addressed_to_us(msg):
            return
        if is_int:
            params = (msg.param1, msg.param2, msg.param3, msg.param4, float("nan"), float("nan"), msg.z)
            res = translate(msg.command, params, is_int=True, frame=msg.frame, x=msg.x, y=msg.y,
                            geo_to_ned=self._geo_to_ned, home_alt_amsl_m=self._home_alt_amsl())
        else:
            params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
            res = translate(msg.command, params, geo_to_ned=self._geo_to_ned, home_alt_amsl_m=self._home_alt_amsl())
        result = res if isinstance(res, CommandResult) else self.fc.command(res)
        ls.link.send(M.MAVLink_command_ack_message(msg.command, int(result), 0, 0, msg.get_srcSystem(),
                                                   msg.get_srcComponent()))

    def _geo_to_ned(self, lat: float, lon: float, alt: float) -> tuple[float, float, float]:
        h = self.home
        return geodetic_to_ned(lat, lon, alt, h.lat_deg, h.lon_deg, h.alt_m)

    def _home_alt_amsl(self) -> float | None:
        home = self.fc.home_ned_m
        return None if home is None else self.home.alt_m - home[2]

    # ------------------------------------------------------------------ output
    def tick(self, state: VehicleState | None) -> None:
        """Heartbeat on the wall clock; streams on the fc's clock; events as STATUSTEXT."""
        now = time.monotonic()
        if now >= self._hb_due:
            self._hb_due = now + 1.0
            hb = self._msg_heartbeat()
            for ls in self.links:
                ls.link.send(hb)
        while self.fc.events:
            sev, text = self.fc.events.popleft()
            st = M.MAVLink_statustext_message(sev, text[:50].encode())
            for ls in self.links:
                ls.link.send(st)
        # Streams run on the fc's (sim) clock; with the sim gone the state-free ones go on by the wall clock.
        if state is not None:
            self._state = state
            t = state.t_s
        else:
            t = now
        for ls in self.links:
            for s in ls.streams.values():
                if s.interval_s <= 0.0:
                    continue
                if t < s.due_s - s.interval_s:  # the clock changed (sim <-> wall): restart the schedule
                    s.due_s = t
                if t >= s.due_s:
                    s.due_s = t + s.interval_s if t - s.due_s > s.interval_s else s.due_s + s.interval_s
                    if state is None and s.name not in STATE_FREE:
                        continue
                    m = s.build()
                    if m is not None:
                        ls.link.send(m)

    def _boot_ms(self) -> int:
        st = self._state
        return int(st.t_s * 1000) & 0xFFFFFFFF if st is not None else 0

    def _msg_heartbeat(self) -> Any:
        fc = self.fc
        base = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if fc.armed:
            base |= MAV_MODE_FLAG_SAFETY_ARMED
        if self.hil:
            base |= MAV_MODE_FLAG_HIL_ENABLED
        base |= MAV_MODE_FLAG_STABILIZE_ENABLED
        if fc.mode is not Mode.POSCTL:
            base |= MAV_MODE_FLAG_AUTO_ENABLED | MAV_MODE_FLAG_GUIDED_ENABLED
        status = M.MAV_STATE_ACTIVE if fc.armed else M.MAV_STATE_STANDBY
        if not self.sim_link_ok and fc.armed:
            status = M.MAV_STATE_CRITICAL
        return M.MAVLink_heartbeat_message(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_PX4, base, fc.mode.custom_mode,
                                           status, 3)

    def _msg_attitude(self) -> Any:
        st = self._state
        assert st is not None
        phi, theta, psi = euler_from_quat(st.q_wxyz)
        p, q, r = st.w_frd_rad_s
        return M.MAVLink_attitude_message(self._boot_ms(), phi, theta, psi, p, q, r)

    def _msg_attitude_quaternion(self) -> Any:
        st = self._state
        assert st is not None
        w, x, y, z = st.q_wxyz
        p, q, r = st.w_frd_rad_s
        return M.MAVLink_attitude_quaternion_message(self._boot_ms(), w, x, y, z, p, q, r, [0.0, 0.0, 0.0, 0.0])

    def _msg_local_position_ned(self) -> Any:
        st = self._state
        assert st is not None
        return M.MAVLink_local_position_ned_message(self._boot_ms(), *st.p_ned_m, *st.v_ned_m_s)

    def _msg_global_position_int(self) -> Any:
        st = self._state
        assert st is not None
        h = self.home
        lat, lon, alt = ned_to_geodetic(st.p_ned_m, h.lat_deg, h.lon_deg, h.alt_m)
        home = self.fc.home_ned_m or (0.0, 0.0, 0.0)
        rel = home[2] - st.p_ned_m[2]
        _, _, psi = euler_from_quat(st.q_wxyz)
        hdg = round(math.degrees(psi) % 360.0 * 100) % 36000
        v = st.v_ned_m_s
        return M.MAVLink_global_position_int_message(
            self._boot_ms(), round(lat * 1e7), round(lon * 1e7), round(alt * 1000),
            round(rel * 1000), _i16(v[0] * 100), _i16(v[1] * 100), _i16(v[2] * 100), hdg)

    def _msg_extended_sys_state(self) -> Any:
        ls = self.fc.landed_state()
        return M.MAVLink_extended_sys_state_message(0, int(ls))

    def _msg_sys_status(self) -> Any:
        present = (M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL | M.MAV_SYS_STATUS_SENSOR_3D_MAG
                   | M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE | M.MAV_SYS_STATUS_SENSOR_GPS
                   | M.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL | M.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
                   | M.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | M.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
                   | M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | M.MAV_SYS_STATUS_PREARM_CHECK)
        health = present if (self.sim_link_ok and self.fc.prearm_ok()) else present & ~M.MAV_SYS_STATUS_PREARM_CHECK
        if not self.sim_link_ok:
            health &= ~(M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                        | M.MAV_SYS_STATUS_SENSOR_GPS)
        return M.MAVLink_sys_status_message(present, present, health, 0, 16000, -1, -1, 0, 0, 0, 0, 0, 0)

    def _msg_home_position(self) -> Any | None:
        home = self.fc.home_ned_m
        if home is None:
            return None
        h = self.home
        lat, lon, alt = ned_to_geodetic(home, h.lat_deg, h.lon_deg, h.alt_m)
        return M.MAVLink_home_position_message(round(lat * 1e7), round(lon * 1e7), round(alt * 1000),
                                               home[0], home[1], home[2], [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0)


def _i16(x: float) -> int:
    return max(-32768, min(32767, round(x)))


__all__ = ["DEFAULT_RATES", "GcsServer", "LandedState", "MavUdpLink", "TlogWriter"]
