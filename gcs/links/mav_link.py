"""MAVLink client of the ground station (pymavlink, MAVLink 2): waits, commands with their ack, params. I/O shell.

`MavClient(url)` opens a pymavlink connection (e.g. `udpin:0.0.0.0:14540`: listen where the fc sends, as
QGroundControl and MAVSDK do). Every wait is a blocking socket read bounded by wall time, never a sleep.
With `tlog=`, every frame received and sent is appended to a .tlog, one unbuffered record each.
`target_system` filters what `recv()` returns to one vehicle (None: everything, for tests of several).
With `signing_key=`, every frame sent is signed and only signed frames are received (fc.contracts.signing's check).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil

from fc.contracts.mav import mav
from fc.contracts.signing import install, timestamp_ticks
from fc.contracts.tlog import TlogWriter


class MavClient:
    """One MAVLink connection to an autopilot; `recv`/`wait` pump it, `command` gets the COMMAND_ACK."""

    def __init__(self, url: str, *, sysid: int = 255, compid: int = 190, target_system: int | None = 1,
                 tlog: str | Path | None = None, signing_key: bytes | None = None) -> None:
        if signing_key is not None and mavutil.mavlink.WIRE_PROTOCOL_VERSION != "2.0":
            raise ValueError("signing needs MAVLink 2: set MAVLINK20=1 before pymavlink's mavutil is imported")
        self.m = mavutil.mavlink_connection(url, source_system=sysid, source_component=compid)
        self.mav = self.m.mav
        if signing_key is not None:
            install(self.mav, signing_key, timestamp_ticks(time.time()), pass_unsigned=False)
        self.target_system = target_system
        self.seen: list[Any] = []
        self.keep_seen = True
        self._tlog = TlogWriter(tlog) if tlog is not None else None
        if self._tlog is not None:
            writer = self._tlog

            def _logged(msg: Any, *_a: Any, **_k: Any) -> None:
                writer.write(msg.get_msgbuf())

            self.mav.set_send_callback(_logged)

    @property
    def target(self) -> tuple[int, int]:
        return (self.target_system or 1, 1)

    def recv(self, timeout_s: float = 1.0) -> Any | None:
        """The next message of our vehicle, waiting up to `timeout_s` (0: only what is already there)."""
        if timeout_s <= 0.0:
            msg = self.m.recv_match(blocking=False)
        else:
            msg = self.m.recv_match(blocking=True, timeout=timeout_s)
        if msg is None or msg.get_type() == "BAD_DATA":
            return None
        if self._tlog is not None:
            self._tlog.write(msg.get_msgbuf())
        if self.target_system is not None and msg.get_srcSystem() != self.target_system:
            return None
        if self.keep_seen:
            self.seen.append(msg)
        return msg

    def wait(self, mtype: str | tuple[str, ...], cond: Callable[[Any], bool] = lambda _m: True,
             timeout_s: float = 30.0, on_message: Callable[[Any], None] | None = None) -> Any:
        """The first message of that type satisfying `cond` within `timeout_s` of wall time.

        `on_message` sees every message received meanwhile (telemetry keeps flowing while we wait).
        """
        types = (mtype,) if isinstance(mtype, str) else mtype
        deadline = time.monotonic() + timeout_s
        while (remaining := deadline - time.monotonic()) > 0.0:
            msg = self.recv(min(1.0, max(0.01, remaining)))
            if msg is None:
                continue
            if on_message is not None:
                on_message(msg)
            if msg.get_type() in types and cond(msg):
                return msg
        raise TimeoutError(f"no {mtype} within {timeout_s:g} s")

    def command(self, cmd: int, *params: float, timeout_s: float = 5.0, target: tuple[int, int] | None = None,
                on_message: Callable[[Any], None] | None = None) -> Any:
        """COMMAND_LONG and its COMMAND_ACK."""
        ts, tc = target or self.target
        p = list(params) + [0.0] * (7 - len(params))
        self.mav.command_long_send(ts, tc, cmd, 0, *p)
        return self.wait("COMMAND_ACK", lambda m: m.command == cmd, timeout_s, on_message)

    def drain(self) -> int:
        """Discard every datagram already waiting (the telemetry backlog); returns how many."""
        sock = self.m.port
        sock.setblocking(False)
        n = 0
        while True:
            try:
                sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                return n
            n += 1

    def wait_armable(self, timeout_s: float = 30.0, on_message: Callable[[Any], None] | None = None) -> Any:
        """SYS_STATUS with the pre-arm check healthy (MAVSDK's `health.is_armable`)."""
        check = mav.MAV_SYS_STATUS_PREARM_CHECK
        return self.wait("SYS_STATUS", lambda m: bool(m.onboard_control_sensors_health & check), timeout_s, on_message)

    def param_set(self, name: str, wire_value: float, param_type: int = mav.MAV_PARAM_TYPE_REAL32,
                  timeout_s: float = 5.0, retries: int = 3, on_message: Callable[[Any], None] | None = None) -> Any:
        """PARAM_SET until the PARAM_VALUE echo (the value the vehicle holds: equal to ours unless refused)."""
        ts, tc = self.target
        return self._param_exchange(
            name, lambda: self.mav.param_set_send(ts, tc, name.encode(), float(wire_value), param_type),
            timeout_s, retries, on_message)

    def param_get(self, name: str, timeout_s: float = 5.0, retries: int = 3,
                  on_message: Callable[[Any], None] | None = None) -> Any:
        """PARAM_REQUEST_READ until its PARAM_VALUE."""
        ts, tc = self.target
        return self._param_exchange(name, lambda: self.mav.param_request_read_send(ts, tc, name.encode(), -1),
                                    timeout_s, retries, on_message)

    def _param_exchange(self, name: str, send: Callable[[], None], timeout_s: float, retries: int,
                        on_message: Callable[[Any], None] | None) -> Any:
        """`send()` up to `retries` times until a PARAM_VALUE for `name` comes back (UDP may lose either)."""
        for _ in range(retries):
            send()
            try:
                return self.wait("PARAM_VALUE", lambda m: m.param_id == name, timeout_s / retries, on_message)
            except TimeoutError:
                continue
        raise TimeoutError(f"no PARAM_VALUE for {name} within {timeout_s:g} s")

    def send_heartbeat(self) -> None:
        """Our GCS heartbeat (the vehicle's GCS-link-loss failsafe watches it)."""
        self.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def close(self) -> None:
        self.m.close()
        if self._tlog is not None:
            self._tlog.close()
