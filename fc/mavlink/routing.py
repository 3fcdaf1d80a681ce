"""Routing of the ground-station server: one explicit table from message type to handler. Pure.

A handler turns one received message into replies (`Reply`: to the link it came on, or to every link);
a type with no entry is counted in `Router.ignored`. HANDLED names every message the server answers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

from fc.contracts.mav import mav
from fc.flight.controller import FlightController
from fc.mavlink.telemetry import LinkState

HANDLED = frozenset({
    "HEARTBEAT", "COMMAND_LONG", "COMMAND_INT", "SET_POSITION_TARGET_LOCAL_NED", "FOLLOW_TARGET",
    "FILE_TRANSFER_PROTOCOL", "PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET", "MISSION_COUNT",
    "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_REQUEST_LIST",
    "MISSION_ACK", "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT", "SETUP_SIGNING",
})


class Reply(NamedTuple):
    """One message to send: on the link the request came on, or on every link."""

    msg: Any
    to_all: bool = False


Handler = Callable[[LinkState, Any, float], list[Reply]]  # (link, message, wall clock [s]) -> replies


@dataclass(frozen=True)
class Address:
    """Our system and component id, and the addressing filters PX4 applies."""

    sysid: int
    compid: int

    def system(self, msg: Any) -> bool:
        """Addressed to our system, or broadcast."""
        return msg.target_system in (0, self.sysid)

    def component(self, msg: Any) -> bool:
        """Addressed to our system and component (or broadcast)."""
        return msg.target_system in (0, self.sysid) and msg.target_component in (0, self.compid)

    def mission(self, msg: Any) -> bool:
        """PX4's mission filter: our system, and our component, 0, or the mission planner's."""
        return msg.target_system == self.sysid and msg.target_component in (0, self.compid,
                                                                            mav.MAV_COMP_ID_MISSIONPLANNER)


class Rejections:
    """Refused setpoints and messages: counted per kind, told once per kind as a WARNING event."""

    def __init__(self, fc: FlightController):
        self.fc = fc
        self.counts: dict[str, int] = {}

    def __call__(self, what: str, why: str) -> None:
        key = f"{what}: {why}"
        self.counts[key] = self.counts.get(key, 0) + 1
        if self.counts[key] == 1:
            self.fc.events.append((mav.MAV_SEVERITY_WARNING, f"Rejected {key}"))


class Router:
    """Dispatches a received message to its handler by type."""

    def __init__(self, table: dict[str, Handler]):
        self.table = table
        self.ignored: dict[str, int] = {}

    def route(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        t = msg.get_type()
        handler = self.table.get(t)
        if handler is None:
            self.ignored[t] = self.ignored.get(t, 0) + 1
            return []
        return handler(ls, msg, now_wall_s)
