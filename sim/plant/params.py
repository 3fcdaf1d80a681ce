"""The sim's vehicle profiles: `load_profile` (sim/profiles/<name>.yaml or any path) -> VehicleModel, and the
campaign's vehicle variation of one (`vary_model`, `derate_motor`). Pure."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from fc.contracts.schema import ConfigError, load_yaml
from fc.contracts.types import VehicleModel

PROFILE_DIR = Path(__file__).resolve().parent / "profiles"
PROFILES: tuple[str, ...] = ("paper", "paper_decimal", "os4")  # shipped profiles; `paper` is the default


def profile_path(name: str) -> Path:
    """Path of the shipped profile `name`; ConfigError listing the available ones if there is none."""
    path = PROFILE_DIR / f"{name}.yaml"
    if name not in PROFILES or not path.is_file():
        raise ConfigError(f"unknown vehicle profile {name!r} (available: {', '.join(PROFILES)})")
    return path


def load_profile(name_or_path: str | Path) -> VehicleModel:
    """Load a VehicleModel strictly.

    A bare name ("paper", no directory part and no .yaml/.yml suffix) selects sim/profiles/<name>.yaml;
    anything else is read as a file path. Raises ConfigError (naming the file and key) on any problem.
    """
    text = str(name_or_path)
    p = Path(text)
    if isinstance(name_or_path, str) and p.suffix not in (".yaml", ".yml") and len(p.parts) == 1:
        return load_yaml(VehicleModel, profile_path(text))
    return load_yaml(VehicleModel, p)


def vary_model(model: VehicleModel, mass_factor: float, inertia_factors: tuple[float, float, float]) -> VehicleModel:
    """`model` with its mass and inertia scaled, the rotors' top speed kept (thrust_to_weight follows the mass).

    A campaign's vehicle variation: the plant flies the varied model while the fc keeps the nominal one, so
    the controller meets a vehicle it was not tuned for (omega_max is the motors', not the airframe's).
    """
    mass = model.mass_kg * mass_factor
    inertia = (model.inertia_kg_m2[0] * inertia_factors[0], model.inertia_kg_m2[1] * inertia_factors[1],
               model.inertia_kg_m2[2] * inertia_factors[2])
    return dataclasses.replace(model, mass_kg=mass, inertia_kg_m2=inertia,
                               thrust_to_weight=model.thrust_to_weight / mass_factor)


def derate_motor(motors: tuple[float, float, float, float], index: int,
                 efficiency: float) -> tuple[float, float, float, float]:
    """Rotor commands with motor `index` reaching sqrt(efficiency) of its commanded speed, so `efficiency` of its
    thrust (and drag moment, both ~ Omega^2); the first-order lag is linear, so this is exact through it."""
    k = math.sqrt(efficiency)
    out = list(motors)
    out[index] = out[index] * k
    return out[0], out[1], out[2], out[3]
