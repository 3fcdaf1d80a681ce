"""MAVLink's numbers and messages from pymavlink's generated dialect (MAVLink 2, common): the project's one import.

Use `mav.MAV_CMD_COMPONENT_ARM_DISARM`, `mav.MAV_RESULT_DENIED`, `mav.MAVLink_heartbeat_message`, ...; no
module copies a MAVLink number by hand.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mav

__all__ = ["mav"]
