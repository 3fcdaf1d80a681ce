"""FlightContext: the flight status the controller's parts share, and `Goal`, what a flight task asks for. Pure.

The flight tasks and the commander read and write the context; `FlightController` is one (it adds the step,
and its `switch_mode` activates a mode's task).
"""

from __future__ import annotations

from collections import deque
from typing import NamedTuple

from fc.config.tree import FcConfig
from fc.contracts.geometry import geodetic_to_ned
from fc.contracts.modes import Mode
from fc.contracts.types import G_M_S2, ZERO3, Vec3, VehicleState
from fc.estimation.estimator import HomeOrigin
from fc.flight.estimator_health import EstimatorHealth
from fc.flight.geofence import Geofence
from fc.flight.land_detector import LandDetector


class Goal(NamedTuple):
    """Where the active mode wants to go: a point, its velocity, the attraction gain [1/s] and an acceleration
    fed forward to the reference generator (follow-target's lead: the target's acceleration)."""

    p_ned_m: Vec3
    v_ned_m_s: Vec3 = ZERO3
    k_p_1_s: float | None = None  # None: the APF's own k_p (follow-target)
    a_ff_ned_m_s2: Vec3 = ZERO3  # [m/s^2], added after the avoidance (fc.control.refgen)


class FlightContext:
    """The config, the vehicle's flight status (armed, mode, landed, home, yaw setpoint) and the event queue."""

    def __init__(self, cfg: FcConfig, origin: HomeOrigin | None = None) -> None:
        self.cfg = cfg
        self.origin = origin or HomeOrigin()
        self.dt_s = cfg.control_dt_s
        self.hover_thrust_n = cfg.model.mass_kg * G_M_S2
        self.events: deque[tuple[int, str]] = deque(maxlen=64)  # (MAV_SEVERITY, text) for the links to drain
        self.detector = LandDetector(self.hover_thrust_n, cfg.nav.land_detect_s)
        self.armed = False
        self.mode = Mode.HOLD
        self.home_ned_m: Vec3 | None = None
        self.takeoff_alt_m = cfg.nav.takeoff_alt_m
        self.yaw_sp_rad = 0.0  # the yaw setpoint of every mode [rad]
        self.last_state: VehicleState | None = None  # the latest step's state (None before the first)
        self.geofence = Geofence(cfg.fence)  # every target is checked against it, the position at the APF rate
        self.health = EstimatorHealth(cfg.failsafe.pos_fs_eph_m)  # the estimator's status, PX4's checks on it

    @property
    def landed(self) -> bool:
        """On the ground, as the land detector confirmed it (False at boot)."""
        return self.detector.landed

    def event(self, severity: int, text: str) -> None:
        self.events.append((severity, text))

    def switch_mode(self, mode: Mode, last: Goal | None = None) -> None:
        """Activate `mode`'s task from `last` (a finished takeoff's or a reposition's goal; None: where we are)."""
        raise NotImplementedError

    def geo_to_ned(self, lat_deg: float, lon_deg: float, alt_amsl_m: float) -> Vec3:
        o = self.origin
        return geodetic_to_ned(lat_deg, lon_deg, alt_amsl_m, o.lat_deg, o.lon_deg, o.alt_m)

    def home_alt_amsl_m(self) -> float | None:
        home = self.home_ned_m
        return None if home is None else self.origin.alt_m - home[2]
