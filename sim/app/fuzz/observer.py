"""The campaign's ground station: a pymavlink client (sysid 255) that heartbeats and watches the fc's state.

`Observer.pump(timeout)` reads what the fc sent on the GCS link and keeps `state` current (arm, mode and
system status from HEARTBEAT, position from LOCAL_POSITION_NED, STATUSTEXTs with their wall time, WD_*
counters); it sends our HEARTBEAT at 1 Hz of wall time while `heartbeats` is on. The parameter hash
(`_HASH_CHECK`, or the whole list hashed when the fc does not answer it) and the mission count are asked
for on demand. Every wait is a socket read bounded by wall time.
"""

from __future__ import annotations

import hashlib
import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any

from fc.contracts.mav import mav
from fc.contracts.modes import Mode
from fc.contracts.param_wire import param_id_str
from sim.app.harness import Gcs

log = logging.getLogger("quadsitl.fuzz.gcs")

HEARTBEAT_PERIOD_S = 1.0
HASH_CHECK = "_HASH_CHECK"
SAFETY_ARMED = mav.MAV_MODE_FLAG_SAFETY_ARMED


@dataclass
class FcState:
    """What the ground station last saw of the fc."""

    armed: bool | None = None
    custom_mode: int | None = None
    system_status: int | None = None
    heartbeat_wall_s: float = 0.0
    heartbeat_fc_ms: int = 0  # the fc's clock (time_boot_ms of its telemetry) when the last heartbeat came
    heartbeats: int = 0
    position_ned_m: tuple[float, float, float] | None = None
    time_boot_ms: int = 0
    texts: list[tuple[float, int, str]] = field(default_factory=list)  # (wall time, fc time_boot_ms, text)
    counters: dict[str, int] = field(default_factory=dict)  # NAMED_VALUE_INT by name

    @property
    def mode(self) -> Mode | None:
        return None if self.custom_mode is None else Mode.from_custom_mode(self.custom_mode)


class Observer:
    """The real GCS link of the campaign: heartbeats, state, commands with their ACK, the param hash."""

    def __init__(self, port: int, sysid: int = 255, *, key: bytes | None = None) -> None:
        """`key`: sign everything we send (MAVLink 2 signing); unsigned telemetry is still read."""
        self.gcs = Gcs(port, sysid=sysid)
        if key is not None:
            self.gcs.m.setup_signing(key, sign_outgoing=True, allow_unsigned_callback=lambda _mav, _msgid: True)
        self.gcs.keep_seen = False
        self.gcs.heartbeats = False  # the harness's client heartbeats by itself; ours go by `self.heartbeats`
        self.state = FcState()
        self.heartbeats = True
        self._last_hb_sent = 0.0
        self._hash_check: bool | None = None  # does the fc answer _HASH_CHECK? (None: not asked yet)
        self.acks: list[Any] = []

    def close(self) -> None:
        self.gcs.close()

    @property
    def mav(self) -> Any:
        return self.gcs.mav

    def send_raw(self, data: bytes, addr: tuple[str, int]) -> None:
        """Bytes from the GCS's own address (its socket) to `addr`."""
        self.gcs.m.port.sendto(data, addr)

    @property
    def last_heartbeat_sent_s(self) -> float:
        """time.monotonic() of our last HEARTBEAT."""
        return self._last_hb_sent

    def beat(self) -> None:
        now = time.monotonic()
        if self.heartbeats and now - self._last_hb_sent >= HEARTBEAT_PERIOD_S:
            self._last_hb_sent = now
            self.gcs.send_heartbeat()

    def _on(self, msg: Any) -> None:
        t = msg.get_type()
        st = self.state
        if t == "HEARTBEAT" and msg.get_srcComponent() == mav.MAV_COMP_ID_AUTOPILOT1:
            st.armed = bool(msg.base_mode & SAFETY_ARMED)
            st.custom_mode = int(msg.custom_mode)
            st.system_status = int(msg.system_status)
            st.heartbeat_wall_s = time.monotonic()
            st.heartbeat_fc_ms = st.time_boot_ms
            st.heartbeats += 1
        elif t == "LOCAL_POSITION_NED":
            st.position_ned_m = (msg.x, msg.y, msg.z)
            st.time_boot_ms = msg.time_boot_ms
        elif t == "STATUSTEXT":
            st.texts.append((time.monotonic(), st.time_boot_ms, str(msg.text)))
        elif t == "NAMED_VALUE_INT":
            st.counters[param_id_str(msg.name)] = int(msg.value)
        elif t == "COMMAND_ACK":
            self.acks.append(msg)

    def pump(self, timeout_s: float = 0.0) -> None:
        """Read everything already there, waiting up to `timeout_s` for the first message; heartbeat if due."""
        self.beat()
        deadline = time.monotonic() + timeout_s
        while True:
            remaining = deadline - time.monotonic()
            msg = self.gcs.recv(remaining if remaining > 0.0 else 0.0)
            if msg is None:
                if remaining <= 0.0:
                    return
                self.beat()
                continue
            self._on(msg)

    def wait(self, mtype: str, cond: Any = lambda _m: True, timeout_s: float = 10.0) -> Any | None:
        """The first `mtype` message with cond(msg) within `timeout_s` (None on timeout), state kept current."""
        deadline = time.monotonic() + timeout_s
        while (remaining := deadline - time.monotonic()) > 0.0:
            self.beat()
            msg = self.gcs.recv(min(0.2, remaining))
            if msg is None:
                continue
            self._on(msg)
            if msg.get_type() == mtype and cond(msg):
                return msg
        return None

    def wait_state(self, cond: Any, timeout_s: float) -> bool:
        """Pump until cond(state) holds (True) or `timeout_s` passes (False)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if cond(self.state):
                return True
            self.pump(0.05)
        return bool(cond(self.state))

    def fresh_heartbeat(self, timeout_s: float = 2.5) -> bool:
        """Wait for a heartbeat newer than now (the mode and arm state as they are now)."""
        n = self.state.heartbeats
        return self.wait_state(lambda s: s.heartbeats > n, timeout_s)

    def command(self, cmd: int, *params: float, timeout_s: float = 2.0) -> int | None:
        """COMMAND_LONG to the fc and its result (None: no ACK within the timeout)."""
        p = list(params) + [0.0] * (7 - len(params))
        self.mav.command_long_send(1, mav.MAV_COMP_ID_AUTOPILOT1, cmd, 0, *p)
        ack = self.wait("COMMAND_ACK", lambda m: m.command == cmd, timeout_s)
        return None if ack is None else int(ack.result)

    def set_param(self, name: str, value: float, timeout_s: float = 2.0) -> float | None:
        self.mav.param_set_send(1, mav.MAV_COMP_ID_AUTOPILOT1, name.encode(), float(value), mav.MAV_PARAM_TYPE_REAL32)
        m = self.wait("PARAM_VALUE", lambda m: param_id_str(m.param_id) == name, timeout_s)
        return None if m is None else float(m.param_value)

    def param_hash(self, timeout_s: float = 3.0) -> str | None:
        """The fc's parameter hash: its `_HASH_CHECK` if it answers one, else a hash of the full list."""
        if self._hash_check is not False:
            self.mav.param_request_read_send(1, mav.MAV_COMP_ID_AUTOPILOT1, HASH_CHECK.encode(), -1)
            m = self.wait("PARAM_VALUE", lambda m: param_id_str(m.param_id) == HASH_CHECK,
                          0.5 if self._hash_check is None else timeout_s)
            if m is not None:
                self._hash_check = True
                return f"{m.param_value!r}"
            if self._hash_check is None:
                self._hash_check = False
                log.info("the fc does not answer %s: hashing the whole parameter list instead", HASH_CHECK)
        values: dict[str, float] = {}
        count: list[int] = []

        def collect(m: Any) -> bool:
            values[param_id_str(m.param_id)] = m.param_value
            count[:] = [m.param_count]
            return len(values) >= m.param_count

        self.mav.param_request_list_send(1, mav.MAV_COMP_ID_AUTOPILOT1)
        if self.wait("PARAM_VALUE", collect, timeout_s) is None:
            return None
        items = sorted((k, "nan" if math.isnan(v) else repr(v)) for k, v in values.items())
        return hashlib.sha256(repr(items).encode()).hexdigest()[:16]

    def mission_count(self, timeout_s: float = 1.5) -> int | None:
        self.mav.mission_request_list_send(1, mav.MAV_COMP_ID_AUTOPILOT1, mav.MAV_MISSION_TYPE_MISSION)
        m = self.wait("MISSION_COUNT", lambda m: m.mission_type == mav.MAV_MISSION_TYPE_MISSION, timeout_s)
        if m is None:
            return None
        self.mav.mission_ack_send(1, mav.MAV_COMP_ID_AUTOPILOT1, mav.MAV_MISSION_ACCEPTED,
                                  mav.MAV_MISSION_TYPE_MISSION)
        return int(m.count)
