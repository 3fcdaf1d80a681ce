"""Ground-station and API links of the fc: PX4-like MAVLink over UDP, and the .tlog of both. I/O shell.

Each link binds a local UDP port and sends to a remote one on 127.0.0.1 (GCS: 18570+i -> 14550, normal
rates; API: 14580+i -> 14540+i, onboard rates), learning the peer's address from what it receives, as
PX4 does. `GcsServer` answers both: HEARTBEAT at 1 Hz of WALL time (even in lockstep), one COMMAND_ACK
per COMMAND_LONG / COMMAND_INT addressed to us, telemetry streams on the fc's (sim) clock, STATUSTEXT for
the controller's events. Every frame in and out goes to the .tlog, flushed per record.

With a world stream (`world_counters`, e.g. fc.links.world_link.WorldLink.counters) the server also sends the
world-stream counters as NAMED_VALUE_INT on every link (names in fc.contracts.world_codec: WD_OVRSIZE, WD_NOTJSON,
WD_NONFIN, WD_TYPE, WD_STALE, WD_SEQ, WD_TOTAL and the WORLD_OK bit mask): each one when its value
changes, and all of them every second of the fc's clock so a late ground station sees them; and a
STATUSTEXT (NOTICE) `World: N dropped (class n, ...)` when the drop total changes, at most one per second
of wall time (a change inside that second is told when it ends). A text over 50 characters goes out as
MAVLink 2 STATUSTEXT chunks (one id, chunk_seq 0, 1, ...), as PX4 does.
"""

from __future__ import annotations

import logging
import math
import os
import socket
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

os.environ.setdefault("MAVLINK20", "1")
from fc.config.params import ParamError, ParamStore, decode_value, encode_value, param_id_bytes, param_id_str
from fc.contracts.geometry import euler_from_quat, ned_to_geodetic
from fc.contracts.hil_codec import FastFrame
from fc.contracts.mav import mav as mavlink2
from fc.contracts.modes import CommandResult, Mode
from fc.contracts.tlog import TlogWriter
from fc.contracts.types import HomeOrigin, Obstacle, OffboardSetpoint, VehicleState
from fc.contracts.world_codec import TOTAL_NAME, drop_summary, named_values
from fc.flight.battery import Battery
from fc.flight.controller import FlightController
from fc.flight.mission import MissionItem, MissionResult
from fc.mavlink.commands import (
    REQUEST_AUTOPILOT_CAPABILITIES,
    REQUEST_MESSAGE,
    SET_MESSAGE_INTERVAL,
    translate,
)
from fc.mavlink.mission_protocol import (
    MissionProtocol,
    OutAck,
    OutCount,
    OutCurrent,
    OutItem,
    OutItemReached,
    OutRequestInt,
)

log = logging.getLogger(__name__)

M = mavlink2
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_AUTO_ENABLED = 4
MAV_MODE_FLAG_GUIDED_ENABLED = 8
MAV_MODE_FLAG_STABILIZE_ENABLED = 16
MAV_MODE_FLAG_HIL_ENABLED = 32
MAV_MODE_FLAG_SAFETY_ARMED = 128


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
        self.send_frame(msg.pack(self.mav))

    def send_frame(self, buf: bytes) -> None:
        """Send one frame packed with `self.mav.seq` (and log it); the link's sequence number moves on by one."""
        mav = self.mav
        mav.seq = (mav.seq + 1) & 0xFF  # MAVLink.send would; pack() alone does not
        self._sendto(buf)
        if self.tlog is not None:
            self.tlog.write(buf)

    def send_frames(self, frames: list[bytes]) -> None:
        """Frames already packed (each with its own seq) in as few datagrams as fit DATAGRAM_BYTES, as PX4 fills
        its network buffer; every frame logged."""
        if not frames:
            return
        start, size = 0, 0
        for i, f in enumerate(frames):
            if size + len(f) > DATAGRAM_BYTES and i > start:
                self._sendto(b"".join(frames[start:i]))
                start, size = i, 0
            size += len(f)
        self._sendto(b"".join(frames[start:]))
        if self.tlog is not None:
            self.tlog.write_many(frames)

    def _sendto(self, data: bytes) -> None:
        try:
            self.sock.sendto(data, self.peer)
        except OSError as exc:
            log.debug("%s: send error %s", self.name, exc)

    def close(self) -> None:
        self.sock.close()


@dataclass
class Stream:
    """One periodic telemetry message on one link."""

    name: str
    interval_s: float
    build: Callable[[], Any | None]
    due_s: float = 0.0
    fast: FastFrame | None = None  # with `values`: packed without a pymavlink message object (same bytes)
    values: Callable[[], tuple[Any, ...]] | None = None  # the payload in wire order


# Default stream rates [Hz] per link kind, from PX4's mavlink_main.cpp (normal, onboard).
DEFAULT_RATES: dict[str, tuple[float, float]] = {
    "SYS_STATUS": (1.0, 5.0),
    "ATTITUDE": (15.0, 100.0),
    "ATTITUDE_QUATERNION": (10.0, 50.0),
    "LOCAL_POSITION_NED": (30.0, 30.0),
    "GLOBAL_POSITION_INT": (5.0, 50.0),
    "EXTENDED_SYS_STATE": (1.0, 5.0),
    "HOME_POSITION": (0.5, 0.5),
    "GPS_RAW_INT": (5.0, 10.0),
    "ALTITUDE": (1.0, 10.0),
    "VFR_HUD": (4.0, 10.0),
    "BATTERY_STATUS": (0.5, 0.5),
    "MISSION_CURRENT": (1.0, 1.0),
}
# Messages REQUEST_MESSAGE can produce besides the streams.
ON_REQUEST = ("AUTOPILOT_VERSION",)  # PROTOCOL_VERSION (300) is not in pymavlink's dialects: UNSUPPORTED
FLIGHT_SW_VERSION = (1 << 24) | (16 << 16) | (0 << 8) | 255  # reported as PX4 v1.16.0 release (QGC decodes it)
CAPABILITIES = (M.MAV_PROTOCOL_CAPABILITY_MISSION_INT | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT | M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
                | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED | M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE | M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
# SET_POSITION_TARGET_LOCAL_NED type_mask bits (POSITION_TARGET_TYPEMASK)
MASK_POS, MASK_VEL, MASK_ACC = 0x7, 0x38, 0x1C0
MASK_FORCE, MASK_YAW, MASK_YAW_RATE = 0x200, 0x400, 0x800
FRAME_LOCAL_NED, FRAME_BODY_NED = 1, 8
FTP_NAK, FTP_ERR_FAIL, FTP_ERR_FILE_NOT_FOUND = 129, 1, 10
STATUSTEXT_CHARS = 50
DATAGRAM_BYTES = 1400  # telemetry frames due together share a UDP datagram up to this size (an Ethernet MTU)
WORLD_VALUES_PERIOD_S = 1.0  # every world NAMED_VALUE_INT again, on the fc's clock
WORLD_TEXT_PERIOD_S = 1.0  # at most one world STATUSTEXT per this much wall time
SEV_NOTICE = 5
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1


# Streams packed by fc.contracts.hil_codec.FastFrame from `_vals_<name>` (the hot ones; byte-identical to pymavlink).
FAST_STREAMS = {name: FastFrame(getattr(M, f"MAVLink_{name.lower()}_message"))
                for name in ("ATTITUDE", "ATTITUDE_QUATERNION", "LOCAL_POSITION_NED", "GLOBAL_POSITION_INT",
                             "ALTITUDE", "SYS_STATUS", "EXTENDED_SYS_STATE", "GPS_RAW_INT", "VFR_HUD")}

STATE_FREE = frozenset({"SYS_STATUS", "EXTENDED_SYS_STATE", "HOME_POSITION", "BATTERY_STATUS", "MISSION_CURRENT"})


@dataclass
class LinkState:
    """Per-link stream table."""

    link: MavUdpLink
    streams: dict[str, Stream] = field(default_factory=dict)


class GcsServer:
    """PX4-compatible ground-station surface over one or more MAVLink links."""

    def __init__(self, fc: FlightController, links: list[MavUdpLink], home: HomeOrigin, sysid: int,
                 compid: int = 1, hil: bool = True, world_counters: Callable[[], Mapping[str, int]] | None = None):
        self.fc = fc
        if home != fc.origin:
            raise ValueError("the link and the controller must share one home origin")
        self.home = home
        self.sysid = sysid
        self.compid = compid
        self.hil = hil
        self.links = [LinkState(link) for link in links]
        self._hb_due = 0.0
        self._t0_wall = time.monotonic()
        self.sim_link_ok = False
        self._state: VehicleState | None = None
        self.battery = Battery()
        self.ignored: dict[str, int] = {}
        self.rejected: dict[str, int] = {}
        self._handlers = {t: getattr(self, f"_on_{t.lower()}") for t in (
            "COMMAND_LONG", "COMMAND_INT", "SET_POSITION_TARGET_LOCAL_NED", "FOLLOW_TARGET",
            "FILE_TRANSFER_PROTOCOL", "PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET", "MISSION_COUNT",
            "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_REQUEST_LIST",
            "MISSION_ACK", "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT", "HEARTBEAT")}
        self._gcs_heartbeat_wall: float | None = None
        self._gcs_lost = False
        self.missions = MissionProtocol(fc.mission)
        self._mission_current: tuple[int, int, int] | None = None
        self.params = ParamStore(fc.cfg)
        self.world_counters = world_counters
        self._world_sent: dict[str, int] = {}
        self._world_due_s = 0.0
        self._world_text_total = 0
        self._world_text_due = 0.0
        self._text_id = 0
        self._link_commands = {
            REQUEST_MESSAGE: self._cmd_request_message,
            SET_MESSAGE_INTERVAL: self._cmd_set_message_interval,
            REQUEST_AUTOPILOT_CAPABILITIES: self._cmd_request_autopilot_capabilities,
        }
        for ls in self.links:
            for name, (normal, onboard) in DEFAULT_RATES.items():
                hz = onboard if ls.link.onboard else normal
                ls.streams[name] = Stream(name, 1.0 / hz, getattr(self, f"_msg_{name.lower()}"),
                                          fast=FAST_STREAMS.get(name),
                                          values=getattr(self, f"_vals_{name.lower()}", None))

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
        handler = self._handlers.get(t)
        if handler is not None:
            handler(ls, msg)
        else:
            self.ignored[t] = self.ignored.get(t, 0) + 1

    def _on_command_long(self, ls: LinkState, msg: Any) -> None:
        self._command(ls, msg, False)

    def _on_command_int(self, ls: LinkState, msg: Any) -> None:
        self._command(ls, msg, True)

    def _reject(self, what: str, why: str) -> None:
        """A refused setpoint or message: counted, said once per kind."""
        key = f"{what}: {why}"
        self.rejected[key] = self.rejected.get(key, 0) + 1
        if self.rejected[key] == 1:
            self.fc.events.append((4, f"Rejected {key}"))

    def _on_heartbeat(self, ls: LinkState, msg: Any) -> None:
        """A ground station's heartbeat keeps the GCS link alive (the failsafe runs on the wall clock)."""
        if msg.type == M.MAV_TYPE_GCS and msg.get_srcSystem() != self.sysid:
            self._gcs_heartbeat_wall = time.monotonic()
            if self._gcs_lost:
                self._gcs_lost = False
                self.fc.gcs_link_regained()

    def _check_gcs_link(self, now: float) -> None:
        last = self._gcs_heartbeat_wall
        if last is not None and not self._gcs_lost and now - last > self.fc.cfg.failsafe.gcs_loss_s:
            self._gcs_lost = True
            self.fc.gcs_link_lost()

    # ------------------------------------------------------------------ missions
    def _mission_for_us(self, msg: Any) -> bool:
        """PX4's filter: our system, and our component, 0, or 190 (MAV_COMP_ID_MISSIONPLANNER)."""
        return msg.target_system == self.sysid and msg.target_component in (0, self.compid, 190)

    def _mission_out(self, ls: LinkState, outs: list[Any]) -> None:
        for o in outs:
            m = _mission_message(o)
            if m is None:
                self.fc.events.append((o.severity, o.text))
            elif isinstance(o, OutCurrent):
                for other in self.links:
                    other.link.send(m)
            else:
                ls.link.send(m)

    @staticmethod
    def _sender(msg: Any) -> tuple[int, int]:
        return msg.get_srcSystem(), msg.get_srcComponent()

    def _on_mission_count(self, ls: LinkState, msg: Any) -> None:
        if self._mission_for_us(msg):
            self._mission_out(ls, self.missions.on_count(self._sender(msg), msg.count, msg.mission_type,
                                                         time.monotonic()))

    def _on_mission_item_int(self, ls: LinkState, msg: Any) -> None:
        if self._mission_for_us(msg):
            self._mission_out(ls, self.missions.on_item(self._sender(msg), MissionItem.from_fields(msg),
                                                        time.monotonic()))

    def _on_mission_item(self, ls: LinkState, msg: Any) -> None:
        """Legacy float MISSION_ITEM: refused (PX4 asks for the INT form)."""
        if self._mission_for_us(msg):
            ls.link.send(M.MAVLink_mission_ack_message(msg.get_srcSystem(), msg.get_srcComponent(),
                                                       int(MissionResult.UNSUPPORTED), msg.mission_type))

    def _on_mission_request_int(self, ls: LinkState, msg: Any) -> None:
        if self._mission_for_us(msg):
            self._mission_out(ls, self.missions.on_request(self._sender(msg), msg.seq, msg.mission_type,
                                                           time.monotonic()))

    _on_mission_request = _on_mission_request_int  # legacy request: answered with MISSION_ITEM_INT too

    def _on_mission_request_list(self, ls: LinkState, msg: Any) -> None:
        if self._mission_for_us(msg):
            self._mission_out(ls, self.missions.on_request_list(self._sender(msg), msg.mission_type,
                                                                time.monotonic()))

    def _on_mission_ack(self, ls: LinkState, msg: Any) -> None:
        if self._mission_for_us(msg):
            self._mission_out(ls, self.missions.on_ack(self._sender(msg), msg.type, msg.mission_type,
                                                       time.monotonic()))

    def _on_mission_clear_all(self, ls: LinkState, msg: Any) -> None:
        if self._mission_for_us(msg):
            self._mission_out(ls, self.missions.on_clear_all(self._sender(msg), msg.mission_type,
                                                             time.monotonic()))

    def _on_mission_set_current(self, ls: LinkState, msg: Any) -> None:
        if self._mission_for_us(msg):
            self._mission_out(ls, self.missions.on_set_current(self._sender(msg), msg.seq, time.monotonic()))

    def _msg_mission_current(self) -> Any:
        return _mission_message(self.missions.current_message())

    # ------------------------------------------------------------------ parameters
    def _param_value(self, name: str) -> Any:
        spec = self.params.spec(name)
        value = encode_value(spec.kind, self.params.get(name))
        return M.MAVLink_param_value_message(param_id_bytes(name), value, spec.mav_type, self.params.count,
                                             self.params.index_of(name))

    def _on_param_request_list(self, ls: LinkState, msg: Any) -> None:
        if msg.target_system not in (0, self.sysid):
            return
        for name in self.params.names():
            ls.link.send(self._param_value(name))

    def _on_param_request_read(self, ls: LinkState, msg: Any) -> None:
        if not self._addressed_to_us(msg):
            return
        try:
            name = self.params.name_at(msg.param_index) if msg.param_index >= 0 else param_id_str(msg.param_id)
            self.params.spec(name)
        except (ParamError, KeyError, IndexError):
            self._reject("param read", "unknown parameter")
            return
        ls.link.send(self._param_value(name))

    def _on_param_set(self, ls: LinkState, msg: Any) -> None:
        """PARAM_SET: checked (type, range, cross rules), applied live, echoed; a refusal echoes the old value."""
        if not self._addressed_to_us(msg):
            return
        name = param_id_str(msg.param_id)
        try:
            spec = self.params.spec(name)
        except (ParamError, KeyError):
            self._reject("param set", f"unknown {name}"[:30])
            return
        try:
            value = decode_value(spec.kind, msg.param_value, msg.param_type)
            cfg = self.params.set(name, value)
            self.fc.reconfigure(cfg)
        except (ParamError, ValueError) as exc:
            self.fc.events.append((4, f"{name}: {exc}"))
        for other in self.links:  # PX4 broadcasts the new value on every link
            other.link.send(self._param_value(name))

    def _on_set_position_target_local_ned(self, ls: LinkState, msg: Any) -> None:
        if not self._addressed_to_us(msg):
            return
        sp = offboard_setpoint(msg, self._yaw())
        if isinstance(sp, str):
            self._reject("setpoint", sp)
            return
        self.fc.set_offboard_setpoint(sp)

    def _on_follow_target(self, ls: LinkState, msg: Any) -> None:
        vals = (msg.lat, msg.lon, msg.alt, *msg.vel)
        if not all(math.isfinite(v) for v in vals) or not (-90e7 <= msg.lat <= 90e7 and -180e7 <= msg.lon <= 180e7):
            self._reject("FOLLOW_TARGET", "bad position")
            return
        p = self.fc.geo_to_ned(msg.lat * 1e-7, msg.lon * 1e-7, msg.alt)
        v = tuple(float(x) for x in msg.vel) if msg.est_capabilities & 2 else (0.0, 0.0, 0.0)
        self.fc.set_external_target(Obstacle("follow_target", p, v, 0.0))  # type: ignore[arg-type]

    def _on_file_transfer_protocol(self, ls: LinkState, msg: Any) -> None:
        """MAVLink FTP is not supported: a fast NAK so MAVProxy and QGroundControl move on."""
        if msg.target_system not in (0, self.sysid):
            return
        req = bytes(msg.payload)
        if len(req) < 12:
            return
        seq = req[0] | (req[1] << 8)
        opcode = req[3]
        err = FTP_ERR_FILE_NOT_FOUND if opcode in (3, 4, 5, 6, 13, 14) else FTP_ERR_FAIL
        payload = bytearray(251)
        payload[0:2] = ((seq + 1) & 0xFFFF).to_bytes(2, "little")
        payload[2] = req[2]  # session
        payload[3] = FTP_NAK
        payload[4] = 1  # size
        payload[5] = opcode  # req_opcode
        payload[12] = err
        ls.link.send(M.MAVLink_file_transfer_protocol_message(0, msg.get_srcSystem(), msg.get_srcComponent(),
                                                              list(payload)))

    def _addressed_to_us(self, msg: Any) -> bool:
        return msg.target_system in (0, self.sysid) and msg.target_component in (0, self.compid)

    def _command(self, ls: LinkState, msg: Any, is_int: bool) -> None:
        if not self._addressed_to_us(msg):
            return
        link_cmd = self._link_commands.get(msg.command)
        if link_cmd is not None:
            result, after = link_cmd(ls, msg)
            ls.link.send(M.MAVLink_command_ack_message(msg.command, int(result), 0, 0, msg.get_srcSystem(),
                                                       msg.get_srcComponent()))
            if after is not None:
                ls.link.send(after)
            return
        where = {"geo_to_ned": self.fc.geo_to_ned, "home_alt_amsl_m": self.fc.home_alt_amsl_m()}
        if is_int:
            params = (msg.param1, msg.param2, msg.param3, msg.param4, float("nan"), float("nan"), msg.z)
            res = translate(msg.command, params, is_int=True, frame=msg.frame, x=msg.x, y=msg.y, **where)
        else:
            params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
            res = translate(msg.command, params, **where)
        result = res if isinstance(res, CommandResult) else self.fc.command(res)
        ls.link.send(M.MAVLink_command_ack_message(msg.command, int(result), 0, 0, msg.get_srcSystem(),
                                                   msg.get_srcComponent()))

    # ------------------------------------------------------------------ link-level commands
    def _cmd_request_message(self, ls: LinkState, msg: Any) -> tuple[CommandResult, Any | None]:
        """REQUEST_MESSAGE (512): ACK, then one instance of the message."""
        name = _msg_name(msg.param1)
        if name is None or (name not in ls.streams and name not in ON_REQUEST):
            return CommandResult.UNSUPPORTED, None
        built = getattr(self, f"_msg_{name.lower()}")() if (self._state is not None or name in STATE_FREE
                                                            or name in ON_REQUEST) else None
        if built is None:
            return CommandResult.TEMPORARILY_REJECTED, None
        return CommandResult.ACCEPTED, built

    def _cmd_request_autopilot_capabilities(self, ls: LinkState, msg: Any) -> tuple[CommandResult, Any | None]:
        return CommandResult.ACCEPTED, self._msg_autopilot_version()

    def _cmd_set_message_interval(self, ls: LinkState, msg: Any) -> tuple[CommandResult, Any | None]:
        """SET_MESSAGE_INTERVAL (511): param2 us, -1 stop, 0 default; HEARTBEAT fixed; unknown -> UNSUPPORTED."""
        name = _msg_name(msg.param1)
        interval = msg.param2
        if name == "HEARTBEAT":
            return CommandResult.DENIED, None
        if name is None or name not in ls.streams or not math.isfinite(interval):
            return CommandResult.UNSUPPORTED, None
        extra = [getattr(msg, f"param{i}", 0.0) for i in (3, 4)]
        if any(x not in (0.0,) and not math.isnan(x) for x in extra):
            return CommandResult.DENIED, None
        s = ls.streams[name]
        if interval == -1.0:
            s.interval_s = 0.0
        elif interval == 0.0:
            normal, onboard = DEFAULT_RATES[name]
            s.interval_s = 1.0 / (onboard if ls.link.onboard else normal)
        elif interval > 0.0:
            s.interval_s = max(interval * 1e-6, 0.001)
        else:
            return CommandResult.DENIED, None
        return CommandResult.ACCEPTED, None


    # ------------------------------------------------------------------ output
    def tick(self, state: VehicleState | None) -> None:
        """Heartbeat on the wall clock; streams on the fc's clock; events as STATUSTEXT."""
        now = time.monotonic()
        if now >= self._hb_due:
            self._hb_due = now + 1.0
            hb = self._msg_heartbeat()
            for ls in self.links:
                ls.link.send(hb)
        self._check_gcs_link(now)
        if self.missions.uploading is not None:
            self._mission_out(self.links[0], self.missions.tick(now))
        while self.fc.mission_reached:
            reached = M.MAVLink_mission_item_reached_message(self.fc.mission_reached.popleft())
            for ls in self.links:
                ls.link.send(reached)
        cur = self.missions.current_message()
        key = (cur.seq, cur.total, int(cur.mission_state))
        if key != self._mission_current:
            self._mission_current = key
            m = _mission_message(cur)
            for ls in self.links:
                ls.link.send(m)
        while self.fc.events:
            self.statustext(*self.fc.events.popleft())
        # Streams run on the fc's (sim) clock; with the sim gone the state-free ones go on by the wall clock.
        if state is not None:
            self._state = state
            t = state.t_s
            st = self.fc.cascade.last_status
            self.battery.update(t, self.fc.armed, st.u[0] if st is not None else 0.0, self.fc.hover_thrust_n)
        else:
            t = now
        if self.world_counters is not None:
            self._world_tick(t, now)
        self.send_streams(state, t)

    def send_streams(self, state: VehicleState | None, t: float) -> None:
        """Every stream due at `t` [s] on every link (with no state only the state-free ones), a link's frames
        in one datagram (measured: a burst every tick beats sending each period's share on the control step)."""
        for ls in self.links:
            link = ls.link
            mav = link.mav
            plain = not mav.signing.sign_outgoing
            out: list[bytes] = []  # this link's due frames: one datagram
            for s in ls.streams.values():
                interval = s.interval_s
                if interval <= 0.0:
                    continue
                due = s.due_s
                if t < due - interval:  # the clock changed (sim <-> wall): restart the schedule
                    due = s.due_s = t
                if t >= due:
                    s.due_s = t + interval if t - due > interval else due + interval
                    if state is None and s.name not in STATE_FREE:
                        continue
                    if s.fast is not None and s.values is not None and plain:
                        out.append(s.fast.frame(mav.seq, mav.srcSystem, mav.srcComponent, *s.values()))
                    else:
                        m = s.build()
                        if m is None:
                            continue
                        out.append(m.pack(mav))
                    mav.seq = (mav.seq + 1) & 0xFF
            if out:
                link.send_frames(out)

    def _world_tick(self, t: float, now_wall: float) -> None:
        """World counters: changed NAMED_VALUE_INTs now, all of them each second of `t`; STATUSTEXT on drops."""
        assert self.world_counters is not None
        counters = self.world_counters()
        values = named_values(counters)
        sent = self._world_sent
        if t >= self._world_due_s or t < self._world_due_s - 2 * WORLD_VALUES_PERIOD_S:  # due, or the clock changed
            self._world_due_s = t + WORLD_VALUES_PERIOD_S
            changed = values
        else:
            changed = {k: v for k, v in values.items() if sent.get(k) != v}
        if changed:
            ms = self._boot_ms()
            for name, v in changed.items():
                m = M.MAVLink_named_value_int_message(ms, name.encode(), max(INT32_MIN, min(INT32_MAX, v)))
                for ls in self.links:
                    ls.link.send(m)
            self._world_sent = values
        total = values[TOTAL_NAME]
        if total != self._world_text_total and now_wall >= self._world_text_due:
            self._world_text_total = total
            self._world_text_due = now_wall + WORLD_TEXT_PERIOD_S
            self.statustext(SEV_NOTICE, drop_summary(counters))

    def statustext(self, severity: int, text: str) -> None:
        """One STATUSTEXT on every link; over 50 characters as MAVLink 2 chunks (id > 0, chunk_seq 0, 1, ...)."""
        data = text.encode("utf-8", "replace")
        if len(data) <= STATUSTEXT_CHARS:
            msgs = [M.MAVLink_statustext_message(severity, data)]
        else:
            self._text_id = self._text_id % 65535 + 1
            n = len(data) // STATUSTEXT_CHARS + 1  # the last chunk is shorter (maybe empty): it ends the text
            msgs = [M.MAVLink_statustext_message(severity, data[i * STATUSTEXT_CHARS:(i + 1) * STATUSTEXT_CHARS],
                                                 self._text_id, i) for i in range(n)]
        for m in msgs:
            for ls in self.links:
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
        if fc.armed and (not self.sim_link_ok or fc.failsafe is not None):
            status = M.MAV_STATE_CRITICAL
        return M.MAVLink_heartbeat_message(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_PX4, base, fc.mode.custom_mode,
                                           status, 3)

    # `_vals_<name>`: a stream's payload in wire order (FAST_STREAMS); `_msg_<name>` builds the message from it
    def _vals_attitude(self) -> tuple[Any, ...]:
        st = self._state
        assert st is not None
        phi, theta, psi = euler_from_quat(st.q_wxyz)
        p, q, r = st.w_frd_rad_s
        return self._boot_ms(), phi, theta, psi, p, q, r

    def _msg_attitude(self) -> Any:
        return M.MAVLink_attitude_message(*self._vals_attitude())

    def _vals_attitude_quaternion(self) -> tuple[Any, ...]:
        st = self._state
        assert st is not None
        w, x, y, z = st.q_wxyz
        p, q, r = st.w_frd_rad_s
        return self._boot_ms(), w, x, y, z, p, q, r, 0.0, 0.0, 0.0, 0.0

    def _msg_attitude_quaternion(self) -> Any:
        v = self._vals_attitude_quaternion()
        return M.MAVLink_attitude_quaternion_message(*v[:8], list(v[8:]))

    def _vals_local_position_ned(self) -> tuple[Any, ...]:
        st = self._state
        assert st is not None
        return self._boot_ms(), *st.p_ned_m, *st.v_ned_m_s

    def _msg_local_position_ned(self) -> Any:
        return M.MAVLink_local_position_ned_message(*self._vals_local_position_ned())

    def _vals_global_position_int(self) -> tuple[Any, ...]:
        st = self._state
        assert st is not None
        h = self.home
        lat, lon, alt = ned_to_geodetic(st.p_ned_m, h.lat_deg, h.lon_deg, h.alt_m)
        home = self.fc.home_ned_m or (0.0, 0.0, 0.0)
        rel = home[2] - st.p_ned_m[2]
        _, _, psi = euler_from_quat(st.q_wxyz)
        hdg = round(math.degrees(psi) % 360.0 * 100) % 36000
        v = st.v_ned_m_s
        return (self._boot_ms(), round(lat * 1e7), round(lon * 1e7), round(alt * 1000),
                round(rel * 1000), _i16(v[0] * 100), _i16(v[1] * 100), _i16(v[2] * 100), hdg)

    def _msg_global_position_int(self) -> Any:
        return M.MAVLink_global_position_int_message(*self._vals_global_position_int())

    def _vals_extended_sys_state(self) -> tuple[Any, ...]:
        return 0, int(self.fc.landed_state())

    def _msg_extended_sys_state(self) -> Any:
        return M.MAVLink_extended_sys_state_message(*self._vals_extended_sys_state())

    def _vals_sys_status(self) -> tuple[Any, ...]:
        present = (M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL | M.MAV_SYS_STATUS_SENSOR_3D_MAG
                   | M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE | M.MAV_SYS_STATUS_SENSOR_GPS
                   | M.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL | M.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
                   | M.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | M.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
                   | M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | M.MAV_SYS_STATUS_PREARM_CHECK)
        health = present if (self.sim_link_ok and self.fc.prearm_ok()) else present & ~M.MAV_SYS_STATUS_PREARM_CHECK
        if not self.sim_link_ok:
            health &= ~(M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                        | M.MAV_SYS_STATUS_SENSOR_GPS)
        # wire order: present, enabled, health, load, voltage [mV], current, drop rate, 5 error counters,
        # battery remaining, the three extended masks
        return present, present, health, 0, 16000, -1, 0, 0, 0, 0, 0, 0, -1, 0, 0, 0

    def _msg_sys_status(self) -> Any:
        v = self._vals_sys_status()
        return M.MAVLink_sys_status_message(*v[:6], v[12], *v[6:12], *v[13:])

    def _msg_home_position(self) -> Any | None:
        home = self.fc.home_ned_m
        if home is None:
            return None
        h = self.home
        lat, lon, alt = ned_to_geodetic(home, h.lat_deg, h.lon_deg, h.alt_m)
        return M.MAVLink_home_position_message(round(lat * 1e7), round(lon * 1e7), round(alt * 1000),
                                               home[0], home[1], home[2], [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0)


    def _yaw(self) -> float:
        st = self._state
        return euler_from_quat(st.q_wxyz)[2] if st is not None else 0.0

    def _msg_autopilot_version(self) -> Any:
        uid = 0x5155_4144_0000_0000 | self.sysid  # "QUAD" + instance
        return M.MAVLink_autopilot_version_message(CAPABILITIES, FLIGHT_SW_VERSION, 0, 0, 0, [0] * 8, [0] * 8,
                                                   [0] * 8, 0, 0, uid, [0] * 18)

    def _vals_gps_raw_int(self) -> tuple[Any, ...]:
        st = self._state
        assert st is not None
        h = self.home
        lat, lon, alt = ned_to_geodetic(st.p_ned_m, h.lat_deg, h.lon_deg, h.alt_m)
        v = st.v_ned_m_s
        gs = math.hypot(v[0], v[1])
        cog = round(math.degrees(math.atan2(v[1], v[0])) % 360.0 * 100) % 36000 if gs > 0.2 else 65535
        # wire order: time, lat, lon, alt, eph, epv, vel, cog, fix type (3D), satellites, 6 extensions
        return (int(st.t_s * 1e6), round(lat * 1e7), round(lon * 1e7), round(alt * 1000), 70, 100, round(gs * 100),
                cog, 3, 10, 0, 0, 0, 0, 0, 0)

    def _msg_gps_raw_int(self) -> Any:
        v = self._vals_gps_raw_int()
        return M.MAVLink_gps_raw_int_message(v[0], v[8], *v[1:8], *v[9:])

    def _vals_altitude(self) -> tuple[Any, ...]:
        st = self._state
        assert st is not None
        home = self.fc.home_ned_m or (0.0, 0.0, 0.0)
        amsl = self.home.alt_m - st.p_ned_m[2]
        rel = home[2] - st.p_ned_m[2]
        return int(st.t_s * 1e6), amsl, amsl, -st.p_ned_m[2], rel, float("nan"), -st.p_ned_m[2]

    def _msg_altitude(self) -> Any:
        return M.MAVLink_altitude_message(*self._vals_altitude())

    def _vals_vfr_hud(self) -> tuple[Any, ...]:
        st = self._state
        assert st is not None
        v = st.v_ned_m_s
        gs = math.hypot(v[0], v[1])
        hdg = round(math.degrees(self._yaw()) % 360.0) % 360
        cs = self.fc.cascade.last_status
        thr = round(100 * min(1.0, cs.u[0] / self.fc.cfg.model.u1_max_n)) if cs and self.fc.armed else 0
        return gs, gs, self.home.alt_m - st.p_ned_m[2], -v[2], hdg, thr  # wire order

    def _msg_vfr_hud(self) -> Any:
        v = self._vals_vfr_hud()
        return M.MAVLink_vfr_hud_message(v[0], v[1], v[4], v[5], v[2], v[3])

    def _msg_battery_status(self) -> Any:
        b = self.battery
        mv = int(b.voltage_v * 1000 / b.cells)
        cells = [mv] * b.cells + [65535] * (10 - b.cells)
        return M.MAVLink_battery_status_message(0, 1, 3, 2500, cells, int(b.current_a * 100), int(b.consumed_mah),
                                                -1, round(100 * b.remaining))


def _mission_message(o: Any) -> Any | None:
    """The pymavlink message of a mission-protocol output (None for a STATUSTEXT, which goes to events)."""
    if isinstance(o, OutRequestInt):
        return M.MAVLink_mission_request_int_message(o.target_system, o.target_component, o.seq, o.mission_type)
    if isinstance(o, OutCount):
        return M.MAVLink_mission_count_message(o.target_system, o.target_component, o.count, o.mission_type)
    if isinstance(o, OutItem):
        return M.MAVLink_mission_item_int_message(o.target_system, o.target_component, **o.item.to_fields())
    if isinstance(o, OutAck):
        return M.MAVLink_mission_ack_message(o.target_system, o.target_component, int(o.type), o.mission_type)
    if isinstance(o, OutCurrent):
        return M.MAVLink_mission_current_message(o.seq, o.total, int(o.mission_state), o.mission_mode)
    if isinstance(o, OutItemReached):
        return M.MAVLink_mission_item_reached_message(o.seq)
    return None


def _msg_name(msgid: float) -> str | None:
    """The common-dialect name of a message id given as a float param, or None."""
    if not math.isfinite(msgid) or msgid != int(msgid):
        return None
    cls = M.mavlink_map.get(int(msgid))
    return cls.msgname if cls is not None else None


def offboard_setpoint(msg: Any, yaw_rad: float) -> OffboardSetpoint | str:
    """A validated offboard setpoint from SET_POSITION_TARGET_LOCAL_NED, or the reason it is refused."""
    mask = msg.type_mask
    frame = msg.coordinate_frame
    if frame not in (FRAME_LOCAL_NED, FRAME_BODY_NED):
        return f"frame {frame} unsupported"
    if mask & MASK_FORCE:
        return "force setpoints unsupported"
    groups = []
    for bits, names in ((MASK_POS, ("x", "y", "z")), (MASK_VEL, ("vx", "vy", "vz")), (MASK_ACC, ("afx", "afy", "afz"))):
        used = mask & bits
        if used == bits:
            groups.append(None)
            continue
        if used != 0:
            return "partial axis masks unsupported"
        vals = tuple(float(getattr(msg, n)) for n in names)
        if not all(math.isfinite(x) for x in vals):
            return "non-finite value"
        groups.append(vals)
    p, v, a = groups
    if p is None and v is None and a is None:
        return "nothing to control"
    if p is not None and (abs(p[2]) > 10_000 or math.hypot(p[0], p[1]) > 100_000):
        return "position out of range"
    if v is not None and (math.hypot(v[0], v[1]) > 50.0 or abs(v[2]) > 20.0):
        return "velocity out of range"
    if a is not None and math.sqrt(sum(x * x for x in a)) > 50.0:
        return "acceleration out of range"
    if frame == FRAME_BODY_NED:  # body-yaw-aligned axes (PX4's BODY_NED): rotate by the current yaw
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
    return OffboardSetpoint(p, v, a, yaw, rate)  # type: ignore[arg-type]


def _i16(x: float) -> int:
    return max(-32768, min(32767, round(x)))

