"""The simulator's end of PX4's simulator MAVLink API: a TCP server for one fc at a time. I/O shell.

State, GPS and HIL_SENSOR of one instant go out in ONE sendall; an actuator message answers the HIL_SENSOR
whose time it echoes (or a later one). The answer rules are in sim/README.md.
"""

from __future__ import annotations

import contextlib
import logging
import math
import select
import socket
import struct
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

from fc.contracts.hil_codec import (
    MSG_ID_HIL_ACTUATOR_CONTROLS,
    HilStreamParser,
    encode_hil_gps,
    encode_hil_sensor,
    encode_hil_state_quaternion,
)
from fc.contracts.hil_numbers import HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP, MAV_MODE_FLAG_SAFETY_ARMED
from fc.contracts.mav import mav
from fc.contracts.spin_link import SpinPolicy, spin_recv
from fc.contracts.types import fast_tuple
from sim.plant.sensors import HIL_SENSOR_FIELDS_UPDATED, GpsSample, ImuSample, TruthSample

log = logging.getLogger(__name__)

BASE_PORT = 4560  # PX4: simulator TCP port = 4560 + instance
SIM_COMPID = 51  # the simulator's component id on this link
MOTORS_OFF: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
RECV_BYTES = 65536
STALL_LOG_S = 1.0  # wall time between "still waiting for the fc" checks in lockstep (PX4's plants poll 1 s)


class ActuatorInput(NamedTuple):
    """One HIL_ACTUATOR_CONTROLS as the plant uses it."""

    time_usec: int  # the fc's time stamp (echo of the HIL_SENSOR it answers)
    motors: tuple[float, float, float, float]  # u_1..u_4 in [0, 1]; all 0 when disarmed
    armed: bool  # mode & MAV_MODE_FLAG_SAFETY_ARMED
    lockstep: bool  # flags & 1
    wall_s: float  # time.monotonic() at reception


def motors_from_controls(controls: Sequence[float], mode: int) -> tuple[float, float, float, float]:
    """controls[0..3] clipped to [0, 1] (NaN -> 0), or all 0 unless `mode` has the armed bit."""
    if not mode & MAV_MODE_FLAG_SAFETY_ARMED:
        return MOTORS_OFF
    c0, c1, c2, c3 = controls[0], controls[1], controls[2], controls[3]
    if 0.0 <= c0 <= 1.0 and 0.0 <= c1 <= 1.0 and 0.0 <= c2 <= 1.0 and 0.0 <= c3 <= 1.0:
        return (c0, c1, c2, c3)
    return (
        1.0 if c0 > 1.0 else c0 if c0 >= 0.0 else 0.0,  # NaN fails both comparisons -> 0
        1.0 if c1 > 1.0 else c1 if c1 >= 0.0 else 0.0,
        1.0 if c2 > 1.0 else c2 if c2 >= 0.0 else 0.0,
        1.0 if c3 > 1.0 else c3 if c3 >= 0.0 else 0.0,
    )


@dataclass(slots=True)
class LinkStats:
    """Counters of one SimServer (over all connections)."""

    connections: int = 0
    frames_sent: int = 0
    bytes_sent: int = 0
    bytes_received: int = 0
    actuator_msgs: int = 0
    stale_answers: int = 0  # actuator messages echoing an older HIL_SENSOR (ignored)
    other_msgs: int = 0  # non-HIL messages decoded by pymavlink
    pymavlink_bad_data: int = 0  # frames pymavlink rejected (BAD_DATA)
    send_failures: int = 0


class SimServer:
    """TCP server for the fc: accept, send a period's frames, receive actuator commands, count drops."""

    def __init__(self, host: str = "127.0.0.1", port: int = BASE_PORT, sysid: int = 1, compid: int = SIM_COMPID,
                 *, recv_bytes: int = RECV_BYTES) -> None:
        """Bind and listen (port 0: an ephemeral port, see `address`). OSError if the port is taken."""
        self._sysid = int(sysid)
        self._compid = int(compid)
        self._recv_bytes = int(recv_bytes)
        self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            self._listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self._listener.bind((host, port))
            self._listener.listen(1)
        except OSError:
            self._listener.close()
            raise
        self._listen_timeout: float | None = math.nan  # NaN: not set yet (differs from every timeout)
        self._conn: socket.socket | None = None
        self._conn_timeout: float | None = math.nan
        self._peer = ""
        self._parser = HilStreamParser()
        self._mav = mav.MAVLink(None, srcSystem=self._sysid, srcComponent=self._compid)
        self._mav.robust_parsing = True
        self._seq = 0
        self.stats = LinkStats()
        self.spin: SpinPolicy | None = SpinPolicy()  # lockstep waits busy-poll first (None: block at once)
        self._reset_connection_state()

    def _reset_connection_state(self) -> None:
        self._await_us = -1  # time_usec of the last HIL_SENSOR sent
        self._first_us = -1  # time_usec of the first HIL_SENSOR sent on this connection
        self._answer: ActuatorInput | None = None  # answer to the last HIL_SENSOR
        self._stale: ActuatorInput | None = None  # last stale-looking message since the last send
        self._latest: ActuatorInput | None = None  # latest actuator message of this connection
        self._echo = True  # the fc echoes HIL_SENSOR.time_usec (PX4 does)
        self._heartbeat_seen = False

    # ------------------------------------------------------------------ connection
    @property
    def address(self) -> tuple[str, int]:
        """(host, port) actually bound."""
        host, port = self._listener.getsockname()[:2]
        return str(host), int(port)

    @property
    def connected(self) -> bool:
        return self._conn is not None

    @property
    def peer(self) -> str:
        """host:port of the connected fc ('' if none)."""
        return self._peer

    def accept(self, timeout_s: float | None) -> bool:
        """Wait up to timeout_s [s] (None: forever, 0: poll) for an fc; True if one is connected now."""
        if self._conn is not None:
            return True
        if timeout_s != self._listen_timeout:
            self._listener.settimeout(timeout_s)
            self._listen_timeout = timeout_s
        try:
            conn, addr = self._listener.accept()
        except (TimeoutError, BlockingIOError):
            return False
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        # a kernel receive timeout bounds the blocking reads of `receive(None)` (no poll() before each recv)
        with contextlib.suppress(OSError, struct.error):
            sec = int(STALL_LOG_S)
            conn.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO,
                            struct.pack("@ll", sec, int((STALL_LOG_S - sec) * 1e6)))
        self._conn = conn
        self._conn_timeout = math.nan
        self._peer = f"{addr[0]}:{addr[1]}"
        self._parser.reset()
        self._reset_connection_state()
        self.stats.connections += 1
        log.info("fc connected from %s", self._peer)
        return True

    def disconnect(self, reason: str = "closed by the sim") -> None:
        """Close the fc connection (if any); the next `accept` takes a new fc."""
        conn = self._conn
        if conn is None:
            return
        self._conn = None
        with contextlib.suppress(OSError):
            conn.close()
        log.info("fc disconnected (%s): %s", reason, self._peer)
        self._peer = ""
        self._parser.reset()
        self._reset_connection_state()

    def close(self) -> None:
        """Close the connection and the listening socket."""
        self.disconnect("sim shutting down")
        with contextlib.suppress(OSError):
            self._listener.close()

    def drops(self) -> dict[str, int]:
        """Inbound drops by reason: the fast parser's (garbage in bytes, the rest in frames) and pymavlink's."""
        out = dict(self._parser.drops)
        out["pymavlink_bad_data"] = self.stats.pymavlink_bad_data
        return out

    def dropped_frames(self) -> int:
        """Inbound frames dropped (garbage bytes not included)."""
        return sum(v for k, v in self.drops().items() if k != "garbage_bytes")

    def __enter__(self) -> SimServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ outbound
    def encode(self, t_us: int, truth: TruthSample, gps: GpsSample | None, imu: ImuSample) -> bytes:
        """One period's frames: HIL_STATE_QUATERNION, HIL_GPS (if given), then HIL_SENSOR (id 0), at t_us."""
        s, sysid, compid = self._seq, self._sysid, self._compid
        out = encode_hil_state_quaternion(s, sysid, compid, t_us, *truth)
        if gps is not None:
            s += 1
            out += encode_hil_gps(s, sysid, compid, t_us, *gps, 0, 0)  # receiver id 0, yaw 0 = not available
        s += 1
        out += encode_hil_sensor(s, sysid, compid, t_us, *imu, HIL_SENSOR_FIELDS_UPDATED, 0)
        self._seq = (s + 1) & 0xFF
        return out

    def send(self, data: bytes, t_us: int) -> bool:
        """Send one period's frames (from `encode`, whose HIL_SENSOR is at t_us); False if the fc is gone."""
        conn = self._conn
        if conn is None:
            return False
        try:
            conn.sendall(data)
        except OSError as exc:
            self.stats.send_failures += 1
            self.disconnect(f"send failed: {exc.strerror or exc}")
            return False
        self.stats.bytes_sent += len(data)
        self.stats.frames_sent += 1
        self._await_us = t_us
        if self._first_us < 0:
            self._first_us = t_us
        self._answer = None
        self._stale = None
        return True

    # ------------------------------------------------------------------ inbound
    @property
    def answer(self) -> ActuatorInput | None:
        """The actuator message answering the last HIL_SENSOR sent, once it arrived."""
        return self._answer

    @property
    def latest(self) -> ActuatorInput | None:
        """The latest actuator message of this connection (None before the first, and after a disconnect)."""
        return self._latest

    def receive(self, timeout_s: float | None) -> bool:
        """Read once from the fc, waiting up to timeout_s [s] (0: poll; None: a plain blocking read, which
        returns after STALL_LOG_S without data), and process every complete frame; False if the fc is not
        (any longer) connected."""
        conn = self._conn
        if conn is None:
            return False
        if timeout_s != self._conn_timeout:
            conn.settimeout(timeout_s)
            self._conn_timeout = timeout_s
        try:
            if timeout_s is None and self.spin is not None:
                data = self._spin_read(conn, self.spin)
            else:
                data = conn.recv(self._recv_bytes)
        except (TimeoutError, BlockingIOError, InterruptedError):
            return True
        except OSError as exc:
            self.disconnect(f"receive failed: {exc.strerror or exc}")
            return False
        if not data:
            self.disconnect("connection closed by the fc")
            return False
        self.stats.bytes_received += len(data)
        for fr in self._parser.feed(data):
            f = fr.fields
            if f is not None and fr.msgid == MSG_ID_HIL_ACTUATOR_CONTROLS:
                self._on_actuators(f[0], f[1], f[2], f[3])
            elif f is None:
                self._on_other(fr.raw)
        return True

    def _spin_read(self, conn: socket.socket, spin: SpinPolicy) -> bytes:
        """A blocking read, after busy-polling for up to the spin budget when nothing is waiting yet."""
        n = self._recv_bytes
        budget = spin.budget_s()
        if budget > 0.0:  # (backing off: one blocking recv, no failed poll first)
            data = spin_recv(conn, n, budget)
            if data is not None:
                spin.hit()
                return data
            spin.miss()
        return conn.recv(n)

    def wait_readable(self, timeout_s: float) -> bool:
        """Block up to timeout_s [s] (microsecond resolution, unlike a socket timeout's poll() in whole
        milliseconds) until the fc connection (the listener while none) is readable; True if it is."""
        sock = self._conn if self._conn is not None else self._listener
        try:
            return bool(select.select((sock,), (), (), timeout_s if timeout_s > 0.0 else 0.0)[0])
        except (OSError, ValueError):  # closed under us: let receive/accept find out
            return True

    def wait_answer(self, deadline_s: float | None = None) -> ActuatorInput | None:
        """Block until the answer to the last HIL_SENSOR arrives (returned), the time.monotonic() deadline
        passes or the fc disconnects (None for both)."""
        start = time.monotonic()
        stalls = 0
        timeout: float | None
        while self._answer is None:
            if deadline_s is None:
                timeout = None
            else:
                timeout = deadline_s - time.monotonic()
                if timeout <= 0.0:
                    return None
            before = self.stats.bytes_received
            if not self.receive(timeout):
                return None
            if self._answer is None and deadline_s is None and self.stats.bytes_received == before:
                stalls += 1
                if self._stale is not None and self._echo:
                    log.warning("fc's HIL_ACTUATOR_CONTROLS.time_usec does not echo HIL_SENSOR (got %d, sent %d):"
                                " matching answers by arrival", self._stale.time_usec, self._await_us)
                    self._echo = False
                    self._answer = self._stale
                elif stalls == 1:
                    log.info("lockstep: waiting for the fc to answer HIL_SENSOR at t = %.3f s",
                             self._await_us * 1e-6)
        if stalls:
            log.info("lockstep: fc answered after %.1f s", time.monotonic() - start)
        return self._answer

    def _on_actuators(self, time_usec: int, controls: Sequence[float], mode: int, flags: int) -> None:
        act = fast_tuple(ActuatorInput, (time_usec, motors_from_controls(controls, mode),  # (a step's hot path)
                                         bool(mode & MAV_MODE_FLAG_SAFETY_ARMED),
                                         bool(flags & HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP), time.monotonic()))
        self.stats.actuator_msgs += 1
        self._latest = act
        if time_usec >= self._await_us or time_usec < self._first_us or not self._echo:
            self._answer = act
        else:
            self.stats.stale_answers += 1
            self._stale = act

    def _on_other(self, raw: bytes) -> None:
        try:
            msgs = self._mav.parse_buffer(raw)
        except Exception as exc:  # pymavlink raises assorted errors on malformed input
            self.stats.pymavlink_bad_data += 1
            log.debug("pymavlink rejected a frame: %s", exc)
            return
        for m in msgs or ():
            name = m.get_type()
            if name == "BAD_DATA":
                self.stats.pymavlink_bad_data += 1
                continue
            if name == "HIL_ACTUATOR_CONTROLS":  # e.g. a signed frame the fast path hands over
                self._on_actuators(m.time_usec, m.controls, m.mode, m.flags)
                continue
            self.stats.other_msgs += 1
            if name == "HEARTBEAT":
                if not self._heartbeat_seen:
                    self._heartbeat_seen = True
                    log.info("fc heartbeat: sysid %d, autopilot %d, type %d, armed %s", m.get_srcSystem(),
                             m.autopilot, m.type, bool(m.base_mode & MAV_MODE_FLAG_SAFETY_ARMED))
            else:
                log.debug("ignored %s from the fc", name)
