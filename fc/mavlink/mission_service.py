"""The MISSION_* handlers: decode, call fc.mavlink.mission_protocol, turn its outputs into replies. Pure.

MISSION_CURRENT goes to every link, the protocol's STATUSTEXT to the controller's events, the rest to the
link the request came on; `tick` adds the upload timeouts (for the link the upload came on, `upload_link`),
MISSION_ITEM_REACHED and MISSION_CURRENT on change.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from fc.contracts.mav import mav
from fc.flight.controller import FlightController
from fc.flight.mission import MissionItem, MissionResult
from fc.mavlink.builders import mission_message
from fc.mavlink.mission_protocol import MissionProtocol, OutCurrent
from fc.mavlink.routing import Address, Handler, Reply
from fc.mavlink.telemetry import LinkState


def _sender(msg: Any) -> tuple[int, int]:
    return msg.get_srcSystem(), msg.get_srcComponent()


class MissionService:
    """The mission protocol of one vehicle on its links."""

    def __init__(self, protocol: MissionProtocol, fc: FlightController, address: Address):
        self.protocol = protocol
        self.fc = fc
        self.address = address
        self._current: tuple[int, int, int] | None = None  # the last MISSION_CURRENT told (seq, total, state)
        self.upload_link: LinkState | None = None  # the link the upload in progress came on (its re-requests go there)

    def handlers(self) -> dict[str, Handler]:
        return {
            "MISSION_COUNT": self.on_mission_count,
            "MISSION_ITEM_INT": self.on_mission_item_int,
            "MISSION_ITEM": self.on_mission_item,
            "MISSION_REQUEST_INT": self.on_mission_request_int,
            "MISSION_REQUEST": self.on_mission_request_int,  # legacy request: answered with MISSION_ITEM_INT too
            "MISSION_REQUEST_LIST": self.on_mission_request_list,
            "MISSION_ACK": self.on_mission_ack,
            "MISSION_CLEAR_ALL": self.on_mission_clear_all,
            "MISSION_SET_CURRENT": self.on_mission_set_current,
        }

    def replies(self, outs: Sequence[Any]) -> list[Reply]:
        """The protocol's outputs as replies (its STATUSTEXT goes to the controller's events)."""
        out: list[Reply] = []
        for o in outs:
            m = mission_message(o)
            if m is None:
                self.fc.events.append((o.severity, o.text))
            else:
                out.append(Reply(m, to_all=isinstance(o, OutCurrent)))
        return out

    def on_mission_count(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.mission(msg):
            return []
        sender = _sender(msg)
        out = self.replies(self.protocol.on_count(sender, msg.count, msg.mission_type, now_wall_s))
        if self.protocol.uploading == sender:
            self.upload_link = ls
        return out

    def on_mission_item_int(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.mission(msg):
            return []
        return self.replies(self.protocol.on_item(_sender(msg), MissionItem.from_fields(msg), now_wall_s))

    def on_mission_item(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        """Legacy float MISSION_ITEM: refused (PX4 asks for the INT form)."""
        if not self.address.mission(msg):
            return []
        return [Reply(mav.MAVLink_mission_ack_message(msg.get_srcSystem(), msg.get_srcComponent(),
                                                      int(MissionResult.UNSUPPORTED), msg.mission_type))]

    def on_mission_request_int(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.mission(msg):
            return []
        return self.replies(self.protocol.on_request(_sender(msg), msg.seq, msg.mission_type, now_wall_s))

    def on_mission_request_list(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.mission(msg):
            return []
        return self.replies(self.protocol.on_request_list(_sender(msg), msg.mission_type, now_wall_s))

    def on_mission_ack(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.mission(msg):
            return []
        return self.replies(self.protocol.on_ack(_sender(msg), msg.type, msg.mission_type, now_wall_s))

    def on_mission_clear_all(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.mission(msg):
            return []
        return self.replies(self.protocol.on_clear_all(_sender(msg), msg.mission_type, now_wall_s))

    def on_mission_set_current(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.mission(msg):
            return []
        return self.replies(self.protocol.on_set_current(_sender(msg), msg.seq, now_wall_s))

    def tick(self, now_wall_s: float) -> list[Reply]:
        """Upload timeouts (for `upload_link`), MISSION_ITEM_REACHED, and MISSION_CURRENT when it changed."""
        protocol = self.protocol
        out = self.replies(protocol.tick(now_wall_s)) if protocol.uploading is not None else []
        reached = self.fc.mission_reached
        while reached:
            out.append(Reply(mav.MAVLink_mission_item_reached_message(reached.popleft()), to_all=True))
        cur = protocol.current_message()
        key = (cur.seq, cur.total, int(cur.mission_state))
        if key != self._current:
            self._current = key
            out.append(Reply(mission_message(cur), to_all=True))
        return out
