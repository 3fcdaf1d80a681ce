"""The fc's end of PX4's simulator API: a TCP client to the sim on 4560+i. I/O shell.

PX4's `simulator_mavlink` connects out to the simulator and retries until it is up; so does this. The
fast HIL codec frames the stream; HIL_STATE_QUATERNION, HIL_SENSOR and HIL_GPS come back decoded, the
rest raw. One HIL_ACTUATOR_CONTROLS answers each HIL_SENSOR (id 0), echoing its time_usec.
"""

from __future__ import annotations

import errno
import logging
import os
import socket

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink2

from fc.hil_codec import Frame, HilStreamParser, encode_hil_actuator_controls

log = logging.getLogger(__name__)

MODE_CUSTOM = 1
MODE_ARMED = 128
FLAG_LOCKSTEP = 1
_PAD12 = (0.0,) * 12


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
        self._timeout = 0.0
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
        s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        try:  # PX4 sends one HEARTBEAT at start: some plants (Gazebo, jMAVSim) wait for it before streaming
            s.sendall(self._heartbeat())
        except OSError:
            s.close()
            return False
        s.setblocking(False)
        self._timeout = 0.0
        self.sock = s
        self.parser.reset()
        self.connects += 1
        log.info("connected to the sim at %s:%d", self.host, self.port)
        return True

    def _heartbeat(self) -> bytes:
        """One MAVLink 2 HEARTBEAT as PX4's simulator_mavlink sends it (quadrotor, PX4 autopilot)."""
        mav = mavlink2.MAVLink(None, self.sysid, self.compid)
        return mavlink2.MAVLink_heartbeat_message(2, 12, 0, 0, 0, 3).pack(mav)

    def close(self) -> None:
        if self.sock is not None:
            try:
                self.sock.close()
            finally:
                self.sock = None

    def recv(self, timeout_s: float = 0.0) -> list[Frame] | None:
        """Frames that arrive within `timeout_s` (0: those available now); None when the sim closed the link."""
        s = self.sock
        if s is None:
            return None
        out: list[Frame] = []
        if timeout_s != self._timeout:
            s.settimeout(timeout_s if timeout_s > 0.0 else None)
            if timeout_s <= 0.0:
                s.setblocking(False)
            self._timeout = timeout_s
        while True:
            try:
                data = s.recv(65536)
            except (BlockingIOError, TimeoutError):
                return out
            except OSError as exc:
                if exc.errno in (errno.EAGAIN, errno.EWOULDBLOCK):
                    return out
                log.warning("sim link error: %s", exc)
                self.close()
                return None
            if not data:
                self.close()
                return None
            out.extend(self.parser.feed(data))
            return out

    def send_actuators(self, time_usec: int, motors: tuple[float, float, float, float], armed: bool,
                       lockstep: bool) -> bool:
        """One HIL_ACTUATOR_CONTROLS; False if the link dropped."""
        s = self.sock
        if s is None:
            return False
        frame = encode_hil_actuator_controls(
            self._seq, self.sysid, self.compid, time_usec, motors + _PAD12,
            MODE_CUSTOM | (MODE_ARMED if armed else 0), FLAG_LOCKSTEP if lockstep else 0,
        )
        self._seq = (self._seq + 1) & 0xFF
        try:
            s.sendall(frame)
        except (BlockingIOError, TimeoutError):
            timeout = s.gettimeout()
            s.settimeout(1.0)
            try:
                s.sendall(frame)
            finally:
                s.settimeout(timeout)
        except OSError as exc:
            log.warning("sim link error: %s", exc)
            self.close()
            return False
        return True
