"""The names the command line, the mission file and the parameters share: controllers and APF variants. Pure.

Their order is the parameters' integer encoding (SMC_MODE, APF_VARIANT).
"""

from __future__ import annotations

from typing import Literal, get_args

ControllerName = Literal["st_smc", "nt_st_smc"]
ApfVariant = Literal["dynamic", "khatib"]
CONTROLLERS: tuple[str, ...] = get_args(ControllerName)
APF_VARIANTS: tuple[str, ...] = get_args(ApfVariant)
