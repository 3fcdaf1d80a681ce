"""The sim's typed parameters: vehicle profiles (`load_profile`: sim/profiles/<name>.yaml or any path ->
VehicleModel) and the sensor configuration (`SensorConfig`). Pure; not compiled
(fc.platform.accel: no dataclasses there).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from fc.contracts.schema import ConfigError, load_yaml, num
from fc.contracts.types import ZERO3, Vec3, VehicleModel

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


@dataclass(frozen=True, slots=True)
class SensorConfig:
    """Sensor noise, biases, GPS rate and the home origin (defaults: PX4 SITL at Zurich, Gazebo-like noise)."""

    enabled: bool = True  # false: ideal sensors (no noise, no bias)
    seed: int = num(0, lo=0, doc="noise random seed")
    accel_noise_density: float = num(0.004, lo=0.0, hi=1.0, unit="m/s^2/sqrt(Hz)")
    accel_bias_frd_m_s2: Vec3 = num(ZERO3, lo=-5.0, hi=5.0, unit="m/s^2")
    gyro_noise_density: float = num(3.394e-4, lo=0.0, hi=0.1, unit="rad/s/sqrt(Hz)")
    gyro_bias_frd_rad_s: Vec3 = num(ZERO3, lo=-1.0, hi=1.0, unit="rad/s")
    mag_earth_ned_gauss: Vec3 = num((0.21, 0.015, 0.43), lo=-1.0, hi=1.0, unit="Gauss",
                                    doc="Earth field at home, NED")
    mag_noise_gauss: float = num(0.005, lo=0.0, hi=1.0, unit="Gauss", doc="std per sample")
    mag_bias_frd_gauss: Vec3 = num(ZERO3, lo=-1.0, hi=1.0, unit="Gauss")
    baro_noise_m: float = num(0.1, lo=0.0, hi=100.0, unit="m", doc="std per sample, as altitude")
    baro_bias_m: float = num(0.0, lo=-1000.0, hi=1000.0, unit="m")
    gps_rate_hz: float = num(10.0, lo=0.0, lo_open=True, hi=1000.0, unit="Hz")
    gps_horizontal_noise_m: float = num(0.3, lo=0.0, hi=100.0, unit="m", doc="std of the N and E error")
    gps_vertical_noise_m: float = num(0.5, lo=0.0, hi=100.0, unit="m", doc="std of the D error")
    gps_noise_tau_s: float = num(2.0, lo=0.0, hi=3600.0, unit="s", doc="position error correlation time; 0: white")
    gps_velocity_noise_m_s: float = num(0.05, lo=0.0, hi=10.0, unit="m/s", doc="std per axis")
    gps_eph_m: float = num(1.0, lo=0.0, hi=600.0, unit="m", doc="reported horizontal accuracy")
    gps_epv_m: float = num(1.5, lo=0.0, hi=600.0, unit="m", doc="reported vertical accuracy")
    gps_satellites: int = num(10, lo=0, hi=254)
    home_lat_deg: float = num(47.397742, lo=-89.0, hi=89.0, unit="deg")
    home_lon_deg: float = num(8.545594, lo=-180.0, hi=180.0, unit="deg")
    home_alt_m: float = num(488.0, lo=-500.0, hi=9000.0, unit="m", doc="AMSL of the NED origin")
