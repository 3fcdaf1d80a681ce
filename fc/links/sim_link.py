"""The fc's end of PX4's simulator API: a TCP client to the sim on 4560+i. I/O shell.

PX4's `simulator_mavlink` connects out to the simulator and retries until it is up; so does this. The
fast HIL codec frames the stream; HIL_STATE_QUATERNION, HIL_SENSOR and HIL_GPS come back decoded, the
rest raw. One HIL_ACTUATOR_CONTROLS answers each HIL_SENSOR (id 0), echoing its time_usec.

The socket stays in blocking mode: a wait is one recv() bounded by SO_RCVTIMEO (no poll() before it, as a
Python socket timeout would do), a poll is recv(MSG_DONTWAIT). In lockstep a `SpinPolicy`
(fc.contracts.spin_link, shared with the sim) may busy-poll briefly before blocking.
"""

from __future__ import annotations

import errno
import logging
import socket
import struct

from fc.contracts.hil_codec import Frame, HilStreamParser, encode_heartbeat, encode_hil_actuator_controls
from fc.contracts.hil_numbers import (
    HEARTBEAT_MAVLINK_VERSION,
    HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
    MAV_AUTOPILOT_PX4,
    MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
    MAV_MODE_FLAG_SAFETY_ARMED,
    MAV_STATE_UNINIT,
    MAV_TYPE_QUADROTOR,
)
from fc.contracts.spin_link import SpinPolicy, spin_recv

log = logging.getLogger(__name__)

_PAD12 = (0.0,) * 12
RECV_BYTES = 65536
SEND_TIMEOUT_S = 1.0  # a send blocked this long (the sim stopped reading) drops the link
_DONTWAIT = socket.MSG_DONTWAIT


def _timeval(seconds: float) -> bytes:
    """struct timeval of a timeout > 0 (at least 1 us: an all-zero timeval means no timeout at all)."""
    sec = int(seconds)
    return struct.pack("@ll", sec, max(int((seconds - sec) * 1e6), 0 if sec else 1))


class SimClient:
    """One TCP connection to the simulator, reconnected on demand."""

    def __init__(self, host: str, port: int, sysid: int, compid: int = 1):
        self.host = host
        self.port = port
        self.sysid = sysid
        self.compid = compid
        self.sock: socket.socket | None = None
        self.parser = HilStreamParser()
        self._seq = 0
        self._rcvtimeo = -1.0  # the SO_RCVTIMEO set on the socket [s] (-1: none yet)
        self.connects = 0

    @property
    def connected(self) -> bool:
        return self.sock is not None

    def fileno(self) -> int:
        return self.sock.fileno() if self.sock is not None else -1

    def try_connect(self, timeout_s: float = 0.5) -> bool:
        """One connection attempt; False (quietly) if the sim is not up yet."""
        if self.sock is not None:
            return True
        try:
            s = socket.create_connection((self.host, self.port), timeout=timeout_s)
        except OSError:
            return False
        try:
            s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            # PX4 sends one HEARTBEAT at start: some plants (Gazebo, jMAVSim) wait for it before streaming
            s.sendall(self._heartbeat())
            s.settimeout(None)  # blocking; the kernel timeouts bound every wait
            s.setsockopt(socket.SOL_SOCKET, socket.SO_SNDTIMEO, _timeval(SEND_TIMEOUT_S))
        except OSError:
            s.close()
            return False
        self._rcvtimeo = -1.0
        self.sock = s
        self.parser.reset()
        self.connects += 1
        log.info("connected to the sim at %s:%d", self.host, self.port)
        return True

    def _heartbeat(self) -> bytes:
        """One MAVLink 2 HEARTBEAT as PX4's simulator_mavlink sends it (quadrotor, PX4 autopilot)."""
        return encode_heartbeat(0, self.sysid, self.compid, MAV_TYPE_QUADROTOR, MAV_AUTOPILOT_PX4, 0, 0,
                                MAV_STATE_UNINIT, HEARTBEAT_MAVLINK_VERSION)

    def close(self) -> None:
        if self.sock is not None:
            try:
                self.sock.close()
            finally:
                self.sock = None

    def recv(self, timeout_s: float = 0.0, spin: SpinPolicy | None = None) -> list[Frame] | None:
        """Frames of one read within `timeout_s` (0: those available now; [] if none came); None when the
        sim closed the link. `spin` (lockstep): busy-poll up to its budget before blocking."""
        s = self.sock
        if s is None:
            return None
        try:
            data = self._read(s, timeout_s, spin)
        except OSError as exc:
            if exc.errno in (errno.EAGAIN, errno.EWOULDBLOCK):
                return []
            log.warning("sim link error: %s", exc)
            self.close()
            return None
        if data is None:
            return []
        if not data:
            self.close()
            return None
        return self.parser.feed(data)

    def _read(self, s: socket.socket, timeout_s: float, spin: SpinPolicy | None) -> bytes | None:
        """One recv: a poll (timeout_s <= 0), else a spin (from `spin`'s budget, starting with a poll) and
        then a blocking wait bounded by SO_RCVTIMEO; None if nothing came."""
        if timeout_s <= 0.0:
            try:
                return s.recv(RECV_BYTES, _DONTWAIT)
            except (BlockingIOError, InterruptedError):
                return None
        if spin is not None:
            budget = spin.budget_s()
            if budget > 0.0:
                data = spin_recv(s, RECV_BYTES, budget if budget < timeout_s else timeout_s)
                if data is not None:
                    spin.hit()
                    return data
                spin.miss()
        if timeout_s != self._rcvtimeo:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO, _timeval(timeout_s))
            self._rcvtimeo = timeout_s
        try:
            return s.recv(RECV_BYTES)
        except (BlockingIOError, InterruptedError, TimeoutError):
            return None

    def send_actuators(self, time_usec: int, motors: tuple[float, float, float, float], armed: bool,
                       lockstep: bool) -> bool:
        """One HIL_ACTUATOR_CONTROLS; False if the link dropped (also when the sim stopped reading)."""
        s = self.sock
        if s is None:
            return False
        frame = encode_hil_actuator_controls(
            self._seq, self.sysid, self.compid, time_usec, motors + _PAD12,
            MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (MAV_MODE_FLAG_SAFETY_ARMED if armed else 0),
            HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP if lockstep else 0,
        )
        self._seq = (self._seq + 1) & 0xFF
        try:
            s.sendall(frame)
        except OSError as exc:  # BlockingIOError: SEND_TIMEOUT_S passed with the sim not reading
            log.warning("sim link error: %s", exc)
            self.close()
            return False
        return True
