"""The sim's vehicle profiles: `load_profile` (sim/profiles/<name>.yaml or any path) -> VehicleModel. Pure."""

from __future__ import annotations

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
