"""MAVLink's numbers and messages from pymavlink's generated dialect (MAVLink 2): the project's one import.

The dialect is `development`, as PX4's SITL builds (boards/px4/sitl/default.px4board CONFIG_MAVLINK_DIALECT): a
superset of `common` with the standard-modes messages (AVAILABLE_MODES, CURRENT_MODE, AVAILABLE_MODES_MONITOR);
every `common` message and number is the same in it (tests/fc/contracts/test_mav_dialect.py).
Use `mav.MAV_CMD_COMPONENT_ARM_DISARM`, `mav.MAV_RESULT_DENIED`, `mav.MAVLink_heartbeat_message`, ...; no
module copies a MAVLink number by hand.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import development as mav

__all__ = ["mav"]
