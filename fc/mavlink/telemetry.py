"""The telemetry scheduler: periodic streams per link, their rates, SET_MESSAGE_INTERVAL and REQUEST_MESSAGE.

Streams run on the clock `send_streams` is given (the fc's sim clock; the wall clock while the sim is gone,
when only STATE_FREE streams go out); a link's frames due together leave in one datagram.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import partial
from typing import Any, Protocol

from fc.contracts.hil_codec import FastFrame
from fc.contracts.link_drops import Drop
from fc.contracts.mav import mav
from fc.contracts.modes import CommandResult
from fc.contracts.types import VehicleState
from fc.mavlink.builders import BUILDERS, FAST_STREAMS, VALUES, VehicleView, autopilot_version
from fc.mavlink.standard_modes import available_modes


class Link(Protocol):
    """What the server needs of a link (fc.links.udp.MavUdpLink)."""

    name: str
    onboard: bool
    mav: Any
    signed_only: bool  # unsigned frames refused but HEARTBEAT / RADIO_STATUS (which arrive with msg._signed False)
    drops: Mapping[Drop, int]  # refused frames by class

    @property
    def peer_is_loopback(self) -> bool: ...

    def fileno(self) -> int: ...

    def recv(self) -> list[Any]: ...

    def send(self, msg: Any) -> None: ...

    def send_frames(self, frames: list[bytes]) -> None: ...


@dataclass
class Stream:
    """One periodic telemetry message on one link."""

    name: str
    interval_s: float
    build: Callable[[], Any | None]
    due_s: float = 0.0
    fast: FastFrame | None = None  # with `values`: packed without a pymavlink message object (same bytes)
    values: Callable[[], tuple[Any, ...] | None] | None = None  # the payload in wire order (None: nothing yet)
    needs_state: bool = True  # not sent without a vehicle state (the sim gone)


@dataclass
class LinkState:
    """One link and its stream table."""

    link: Link
    streams: dict[str, Stream] = field(default_factory=dict)


# Default stream rates [Hz] per link kind, from PX4's mavlink_main.cpp (normal, onboard); 0: not streamed by
# default, but SET_MESSAGE_INTERVAL and REQUEST_MESSAGE serve it.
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
    # PX4 mavlink_main.cpp streams_mode_normal / streams_mode_onboard: HIGHRES_IMU and ODOMETRY onboard only
    "HIGHRES_IMU": (0.0, 50.0),
    "ODOMETRY": (0.0, 30.0),
    "SCALED_PRESSURE": (1.0, 1.0),
    "CURRENT_MODE": (0.5, 0.5),  # and at once on a change (GcsServer.tick)
    "ESTIMATOR_STATUS": (0.5, 1.0),  # PX4 mavlink_main.cpp: normal 0.5 Hz, onboard 1 Hz
}
# Messages REQUEST_MESSAGE can produce besides the streams (PROTOCOL_VERSION: from quadsitl.xml, fc.contracts.mav).
ON_REQUEST = ("AUTOPILOT_VERSION", "PROTOCOL_VERSION")
# Messages REQUEST_MESSAGE answers with several instances, by param2 (None: that param2 is DENIED).
INDEXED: dict[str, Callable[[float], list[Any] | None]] = {"AVAILABLE_MODES": available_modes}
# Streams that need no vehicle state (they go on by the wall clock while the sim is gone).
STATE_FREE = frozenset({"SYS_STATUS", "EXTENDED_SYS_STATE", "HOME_POSITION", "BATTERY_STATUS", "MISSION_CURRENT",
                        "CURRENT_MODE"})
MIN_INTERVAL_S = 0.001
# A link command's ACK result and what follows it: nothing, one message or several
LinkCommand = Callable[[LinkState, Any], tuple[CommandResult, Any | list[Any] | None]]


def default_interval_s(name: str, onboard: bool) -> float:
    """A stream's default interval [s] on a normal or onboard link; 0.0: off (also for a message without a
    default rate, e.g. AUTOPILOT_VERSION)."""
    normal, on = DEFAULT_RATES.get(name, (0.0, 0.0))
    rate = on if onboard else normal
    return 1.0 / rate if rate > 0.0 else 0.0


def msg_name(msgid: float) -> str | None:
    """The dialect's name of a message id given as a float param, or None."""
    if not math.isfinite(msgid) or msgid != int(msgid):
        return None
    cls = mav.mavlink_map.get(int(msgid))
    return cls.msgname if cls is not None else None


class Telemetry:
    """Builds each link's streams over one VehicleView, sends what is due, answers the stream commands."""

    def __init__(self, view: VehicleView):
        self.view = view

    def streams(self, onboard: bool) -> dict[str, Stream]:
        """A new stream table at the default rates of a normal (GCS) or onboard (API) link."""
        return {name: self.stream(name, default_interval_s(name, onboard)) for name in DEFAULT_RATES}

    def stream(self, name: str, interval_s: float) -> Stream:
        """One stream of the message `name` (a key of BUILDERS) every `interval_s` [s] (0: off)."""
        v = self.view
        values = VALUES.get(name)
        return Stream(name, interval_s, partial(BUILDERS[name], v), fast=FAST_STREAMS.get(name),
                      values=partial(values, v) if values is not None else None,
                      needs_state=name not in STATE_FREE and name not in ON_REQUEST)

    def send_streams(self, links: list[LinkState], state: VehicleState | None, t: float) -> None:
        """Every stream due at `t` [s] on every link (with no state only the state-free ones), a link's frames
        in one datagram (measured: a burst every tick beats sending each period's share on the control step)."""
        for ls in links:
            link = ls.link
            mav_ = link.mav
            plain = not mav_.signing.sign_outgoing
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
                    if state is None and s.needs_state:
                        continue
                    if s.fast is not None and s.values is not None and plain:
                        vals = s.values()
                        if vals is None:  # nothing to say yet (no sensor sample)
                            continue
                        out.append(s.fast.frame(mav_.seq, mav_.srcSystem, mav_.srcComponent, *vals))
                    else:
                        m = s.build()
                        if m is None:
                            continue
                        out.append(m.pack(mav_))
                    mav_.seq = (mav_.seq + 1) & 0xFF
            if out:
                link.send_frames(out)

    def link_commands(self) -> dict[int, LinkCommand]:
        """The commands the link answers itself (ACK, then the message if any), by MAV_CMD."""
        return {
            mav.MAV_CMD_REQUEST_MESSAGE: self.request_message,
            mav.MAV_CMD_SET_MESSAGE_INTERVAL: self.set_message_interval,
            mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: self.request_autopilot_capabilities,
            mav.MAV_CMD_GET_HOME_POSITION: self.get_home_position,
            mav.MAV_CMD_REQUEST_PROTOCOL_VERSION: self.request_protocol_version,
        }

    def request_message(self, ls: LinkState, msg: Any) -> tuple[CommandResult, Any | list[Any] | None]:
        """REQUEST_MESSAGE: ACK, then one instance of the message (any message we build); nothing to say yet
        (no state, no sensor sample): TEMPORARILY_REJECTED. An INDEXED message: the instances param2 selects, or
        DENIED (PX4: an index it has no message for)."""
        name = msg_name(msg.param1)
        indexed = INDEXED.get(name) if name is not None else None
        if indexed is not None:
            msgs = indexed(msg.param2)
            return (CommandResult.DENIED, None) if msgs is None else (CommandResult.ACCEPTED, msgs)
        return self._one(ls, name)

    def get_home_position(self, ls: LinkState, msg: Any) -> tuple[CommandResult, Any | None]:
        """GET_HOME_POSITION: as REQUEST_MESSAGE(HOME_POSITION) (PX4's mavlink_receiver.cpp); before a home
        TEMPORARILY_REJECTED."""
        return self._one(ls, "HOME_POSITION")

    def request_protocol_version(self, ls: LinkState, msg: Any) -> tuple[CommandResult, Any | None]:
        """REQUEST_PROTOCOL_VERSION (deprecated for REQUEST_MESSAGE(PROTOCOL_VERSION), which QGC 4.x sends): param1
        MAV_BOOL_TRUE: as REQUEST_MESSAGE(PROTOCOL_VERSION) (PX4's mavlink_receiver.cpp); any other value DENIED
        (the spec: values other than 0 and 1 are invalid, and 0 asks for nothing)."""
        if msg.param1 != float(mav.MAV_BOOL_TRUE):
            return CommandResult.DENIED, None
        return self._one(ls, "PROTOCOL_VERSION")

    def _one(self, ls: LinkState, name: str | None) -> tuple[CommandResult, Any | None]:
        """The ACK result and the one message `name` (None: an unknown id)."""
        if name is None or name not in BUILDERS:
            return CommandResult.UNSUPPORTED, None
        ready = self.view.state is not None or name in STATE_FREE or name in ON_REQUEST
        built = BUILDERS[name](self.view) if ready else None
        if built is None:
            return CommandResult.TEMPORARILY_REJECTED, None
        return CommandResult.ACCEPTED, built

    def request_autopilot_capabilities(self, ls: LinkState, msg: Any) -> tuple[CommandResult, Any | None]:
        return CommandResult.ACCEPTED, autopilot_version(self.view)

    def set_message_interval(self, ls: LinkState, msg: Any) -> tuple[CommandResult, Any | None]:
        """SET_MESSAGE_INTERVAL: param2 us, -1 stop, 0 default; any message we build (not yet a stream on the
        link: added); HEARTBEAT fixed; a message we cannot build -> UNSUPPORTED."""
        name = msg_name(msg.param1)
        interval = msg.param2
        if name == "HEARTBEAT":
            return CommandResult.DENIED, None
        if name is None or name not in BUILDERS or not math.isfinite(interval):
            return CommandResult.UNSUPPORTED, None
        if any(x not in (0.0,) and not math.isnan(x) for x in (msg.param3, msg.param4)):
            return CommandResult.DENIED, None
        if interval < 0.0 and interval != -1.0:
            return CommandResult.DENIED, None
        s = ls.streams.get(name)
        if s is None:
            s = ls.streams[name] = self.stream(name, 0.0)
        if interval == -1.0:
            s.interval_s = 0.0
        elif interval == 0.0:
            s.interval_s = default_interval_s(name, ls.link.onboard)
        else:
            s.interval_s = max(interval * 1e-6, MIN_INTERVAL_S)
        return CommandResult.ACCEPTED, None
