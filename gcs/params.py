"""The fc parameters a mission sets, as PARAM_SET triples (name, wire value, MAV_PARAM_TYPE). Pure.

The pairs are fc.contracts.mission_file.config_overrides (the same ones `quadsitl simulate` applies to its
FcConfig), under their names in fc.contracts.param_wire.
"""

from __future__ import annotations

from fc.contracts.mission_file import Mission, config_overrides
from fc.contracts.param_wire import BY_PATH, encode_value, mav_param_type


class MissionParamError(ValueError):
    """A mission override the fc has no parameter for, or an enum value it does not know (names the file)."""


def mission_params(mission: Mission, controller: str | None = None) -> list[tuple[str, float, int]]:
    """(name, wire value, MAV_PARAM_TYPE) for the mission's controller, radius, takeoff height and APF overrides."""
    out = []
    for path, value in config_overrides(mission, controller):
        spec = BY_PATH.get(path)
        if spec is None:
            raise MissionParamError(f"{mission.source}: {path} has no fc parameter")
        if spec.enum is not None:
            if value not in spec.enum:
                raise MissionParamError(f"{mission.source}: {path} = {value!r} is not one of {spec.enum}")
            out.append((spec.name, encode_value("int32", spec.enum.index(value)), mav_param_type("int32")))
        else:
            out.append((spec.name, encode_value("float", float(value)), mav_param_type("float")))
    return out
