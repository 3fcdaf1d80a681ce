"""The flight logic's STATUSTEXT severities: pymavlink's MAV_SEVERITY values, typed `int` for the compiled modules.

(pymavlink's dialect is untyped: a compiled module reading `mav.MAV_SEVERITY_INFO` itself would hold an Any.)
"""

from __future__ import annotations

from typing import Final

from fc.contracts.mav import mav

SEV_CRITICAL: Final[int] = mav.MAV_SEVERITY_CRITICAL
SEV_WARNING: Final[int] = mav.MAV_SEVERITY_WARNING
SEV_INFO: Final[int] = mav.MAV_SEVERITY_INFO
