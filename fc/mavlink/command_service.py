"""COMMAND_LONG / COMMAND_INT: one COMMAND_ACK each. Pure.

The link-level commands (a table by MAV_CMD: REQUEST_MESSAGE, SET_MESSAGE_INTERVAL, ...) are answered by
the link, their message after the ACK; every other command goes through fc.mavlink.commands.translate to
FlightController.command.
"""

from __future__ import annotations

from typing import Any

from fc.contracts.mav import mav
from fc.contracts.modes import CommandResult
from fc.flight.controller import FlightController
from fc.mavlink.commands import check_slots, translate
from fc.mavlink.routing import Address, Handler, Reply
from fc.mavlink.telemetry import LinkCommand, LinkState

NAN = float("nan")


def ack(msg: Any, result: CommandResult) -> Any:
    """The COMMAND_ACK of `msg`, addressed to its sender."""
    return mav.MAVLink_command_ack_message(msg.command, int(result), 0, 0, msg.get_srcSystem(),
                                           msg.get_srcComponent())


class CommandService:
    """Commands addressed to our system and component."""

    def __init__(self, fc: FlightController, address: Address, link_commands: dict[int, LinkCommand]):
        self.fc = fc
        self.address = address
        self.link_commands = link_commands

    def handlers(self) -> dict[str, Handler]:
        return {"COMMAND_LONG": self.on_command_long, "COMMAND_INT": self.on_command_int}

    def on_command_long(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        return self._command(ls, msg, False)

    def on_command_int(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        return self._command(ls, msg, True)

    def _command(self, ls: LinkState, msg: Any, is_int: bool) -> list[Reply]:
        if not self.address.component(msg):
            return []
        if is_int:
            params = (msg.param1, msg.param2, msg.param3, msg.param4, NAN, NAN, msg.z)
            refused = check_slots(msg.command, params, True, msg.frame, msg.x, msg.y)
        else:
            params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
            refused = check_slots(msg.command, params)
        if refused is not None:
            return [Reply(ack(msg, refused))]
        link_cmd = self.link_commands.get(msg.command)
        if link_cmd is not None:
            result, after = link_cmd(ls, msg)
            follow = after if isinstance(after, list) else [] if after is None else [after]
            return [Reply(ack(msg, result))] + [Reply(m) for m in follow]
        fc = self.fc
        geo_to_ned, home_alt = fc.geo_to_ned, fc.home_alt_amsl_m()
        if is_int:
            res = translate(msg.command, params, is_int=True, frame=msg.frame, x=msg.x, y=msg.y,
                            geo_to_ned=geo_to_ned, home_alt_amsl_m=home_alt)
        else:
            res = translate(msg.command, params, geo_to_ned=geo_to_ned, home_alt_amsl_m=home_alt)
        result = res if isinstance(res, CommandResult) else fc.command(res)
        return [Reply(ack(msg, result))]
