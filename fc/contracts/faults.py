"""Injected sensor faults: the `faults:` entries of a mission file and the sim's `--fault` option, one grammar. Pure.

A fault acts on the simulator's sensor models (sim.plant.sensors) from `start_s` for `duration_s` of sim time
(seconds since the simulator started). Vectors carry their frame in their names and are never converted (as
`disturbance:`). The `--fault` value is one entry written as a YAML flow mapping, validated by the same schema:
`--fault '{type: gps_glitch, start_s: 20, duration_s: 10, offset_ned_m: [20, 0, 0]}'`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import yaml

from fc.contracts.schema import ConfigError, from_dict, num
from fc.contracts.types import Vec3

FaultType = Literal["gps_loss", "gps_glitch", "mag_disturbance", "stuck", "nan"]
FaultSensor = Literal["gyro", "accel", "mag", "baro", "gps"]

# type: (required keys, optional keys) besides type, start_s and duration_s
FAULT_KEYS: Mapping[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "gps_loss": ((), ()),  # no HIL_GPS at all
    "gps_glitch": (("offset_ned_m",), ()),  # the reported GPS position jumps by the offset
    "mag_disturbance": (("field_ned_gauss",), ()),  # an added field (a magnet near the vehicle), NED
    "stuck": (("sensor",), ()),  # the sensor repeats its last value from before the fault
    "nan": (("sensor",), ()),  # the sensor's fields are NaN (HIL_GPS has integers only: not the GPS)
}
_OPTIONAL_KEYS = ("sensor", "offset_ned_m", "field_ned_gauss")


@dataclass(frozen=True, slots=True)
class FaultSpec:
    """One sensor fault over [start_s, start_s + duration_s) of sim time."""

    type: FaultType
    start_s: float = num(lo=0.0, hi=1e6, unit="s", doc="sim time the fault begins (the simulator's start is 0)")
    duration_s: float = num(lo=0.0, lo_open=True, hi=1e6, unit="s", doc="how long it lasts")
    sensor: FaultSensor | None = None  # stuck, nan: the sensor
    offset_ned_m: Vec3 | None = None  # gps_glitch: the jump of the reported position, NED [m]
    field_ned_gauss: Vec3 | None = None  # mag_disturbance: the added magnetic field, NED [Gauss]

    def validate(self) -> None:
        required, optional = FAULT_KEYS[self.type]
        for name in _OPTIONAL_KEYS:
            given = getattr(self, name) is not None
            if not given and name in required:
                raise ConfigError(f"{name}: missing required key for type {self.type}")
            if given and name not in required and name not in optional:
                allowed = ", ".join(("type", "start_s", "duration_s", *required, *optional))
                raise ConfigError(f"{name}: not a key of type {self.type} (allowed: {allowed})")
        if self.type == "nan" and self.sensor == "gps":
            raise ConfigError("sensor: HIL_GPS carries integers, which cannot be NaN (use type gps_loss)")
        for name in ("offset_ned_m", "field_ned_gauss"):
            v = getattr(self, name)
            if v is not None and not all(math.isfinite(x) and abs(x) <= 1e6 for x in v):
                raise ConfigError(f"{name}: must be finite and within +-1e6, got {list(v)}")

    @property
    def end_s(self) -> float:
        return self.start_s + self.duration_s

    def active(self, t_s: float) -> bool:
        return self.start_s <= t_s < self.start_s + self.duration_s


def parse_fault(text: str, source: str = "--fault") -> FaultSpec:
    """One `--fault` value (a YAML flow mapping, the mission file's `faults:` entry); ConfigError naming the key."""
    try:
        data: Any = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: not valid YAML ({str(exc).splitlines()[0]})") from exc
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: must be a mapping such as '{{type: gps_loss, start_s: 10, duration_s: 5}}', "
                          f"got {text!r}")
    try:
        return from_dict(FaultSpec, data, source=source)
    except ConfigError as exc:  # a cross-key error names no key of its own
        raise ConfigError(str(exc).replace(f"{source}: <root>: ", f"{source}: ", 1)) from None
