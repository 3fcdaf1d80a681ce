"""A mission ending in NAV_LAND or NAV_RETURN_TO_LAUNCH, started while hovering: it lands, stays landed and
disarms after COM_DISARM_LAND (PX4), in process (FlightController + plant), uploaded through the mission protocol."""

import math

import pytest

from fc.config.tree import load_config
from fc.contracts.geometry import ned_to_geodetic
from fc.contracts.mav import mav
from fc.contracts.modes import CommandResult, Mode
from fc.flight.commands import Arm, SetMode, Takeoff
from fc.flight.controller import FlightController
from fc.flight.land_detector import LandEvent
from fc.flight.mission import MissionItem, MissionResult
from fc.mavlink.mission_protocol import MissionProtocol, OutAck
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant

GCS = (255, 190)
REL_INT = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
HOVER_NED_M = (0.0, 0.0, -5.0)


class Flight:
    """A FlightController flying the plant in process (lockstep), its events logged with the fc time."""

    def __init__(self) -> None:
        cfg = load_config()
        self.fc = FlightController(cfg)
        self.sim = InProcessSim(Plant(load_profile("paper")), control_hz=cfg.control_rate_hz)
        self.log: list[tuple[float, str]] = []
        self.max_up_m = -math.inf  # the highest point above home since `watch` [m]
        self.fly(5, until=self.fc.prearm_ok)

    def step(self) -> None:
        st = self.sim.state()
        self.sim.advance(self.fc.step(st))
        while self.fc.events:
            self.log.append((st.t_s, self.fc.events.popleft()[1]))
        self.max_up_m = max(self.max_up_m, -self.sim.state().p_ned_m[2])

    def fly(self, seconds: float, until=None) -> bool:
        for _ in range(round(seconds * self.fc.cfg.control_rate_hz)):
            self.step()
            if until is not None and until():
                return True
        return until is None

    def texts(self) -> list[str]:
        return [text for _, text in self.log]

    def when(self, text: str) -> float:
        return next(t for t, x in self.log if x == text)

    def upload(self, items: list[MissionItem]) -> None:
        """MISSION_COUNT then each MISSION_ITEM_INT, as a ground station sends them."""
        proto = MissionProtocol(self.fc.mission)
        proto.on_count(GCS, len(items), mav.MAV_MISSION_TYPE_MISSION, 0.0)
        out: list = []
        for it in items:
            out = proto.on_item(GCS, it, 0.0)
        assert out[0] == OutAck(*GCS, MissionResult.ACCEPTED, mav.MAV_MISSION_TYPE_MISSION)


def item(seq: int, command: int, fc: FlightController, n: float = 0.0, e: float = 0.0, z: float = 5.0, *,
         frame: int = REL_INT, here: bool = False) -> MissionItem:
    o = fc.origin
    lat, lon, _ = ned_to_geodetic((n, e, 0.0), o.lat_deg, o.lon_deg, o.alt_m)
    x, y = (0, 0) if here else (round(lat * 1e7), round(lon * 1e7))
    return MissionItem(seq, frame, command, int(seq == 0), 1, 0.0, 0.0, 0.0, math.nan, x, y, z)


def hovering() -> Flight:
    """Taken off to 5 m and holding there (the Hold point the mission must not return to)."""
    f = Flight()
    assert f.fc.command(Arm()) is CommandResult.ACCEPTED
    assert f.fc.command(Takeoff(5.0)) is CommandResult.ACCEPTED
    assert f.fly(30, until=lambda: f.fc.mode is Mode.HOLD)
    f.fly(3)
    assert math.dist(f.sim.state().p_ned_m, HOVER_NED_M) < 0.3
    return f


def waypoints(fc: FlightController) -> list[MissionItem]:
    return [item(0, mav.MAV_CMD_NAV_WAYPOINT, fc, 6.0, 0.0), item(1, mav.MAV_CMD_NAV_WAYPOINT, fc, 6.0, 4.0)]


def land_at_the_end(fc: FlightController) -> list[MissionItem]:
    return [*waypoints(fc), item(2, mav.MAV_CMD_NAV_LAND, fc, 3.0, 4.0, 0.0)]


def land_here_at_the_end(fc: FlightController) -> list[MissionItem]:
    return [*waypoints(fc), item(2, mav.MAV_CMD_NAV_LAND, fc, z=math.nan, here=True)]


def rtl_at_the_end(fc: FlightController) -> list[MissionItem]:
    return [*waypoints(fc), MissionItem(2, mav.MAV_FRAME_MISSION, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH)]


@pytest.mark.parametrize("plan", [land_at_the_end, land_here_at_the_end, rtl_at_the_end])
def test_a_mission_ending_on_the_ground_lands_stays_landed_and_disarms(plan):
    # Given a vehicle holding at 5 m and a mission of waypoints ending in a landing, uploaded
    f = hovering()
    f.upload(plan(f.fc))
    # When the mission is flown
    assert f.fc.command(SetMode(Mode.MISSION)) is CommandResult.ACCEPTED
    f.log.clear()
    assert f.fly(120, until=lambda: not f.fc.armed)
    f.max_up_m = -math.inf
    f.fly(5)  # and a while after
    # Then it landed once, the last item was reached on the ground, it never took off again
    texts = f.texts()
    assert texts.count(LandEvent.TOUCHDOWN.value) == 1
    assert "Mission item 2 reached" in texts
    assert LandEvent.TAKEOFF.value not in texts
    assert f.when("Mission item 2 reached") >= f.when(LandEvent.TOUCHDOWN.value)
    # and it disarmed COM_DISARM_LAND after the touchdown, still in Mission mode, and stayed down
    disarmed = f.when("Disarmed after landing") - f.when(LandEvent.TOUCHDOWN.value)
    assert disarmed == pytest.approx(f.fc.cfg.nav.disarm_land_s, abs=0.01)
    assert f.fc.mode is Mode.MISSION and f.fc.mission.runner.finished
    assert f.fc.landed and f.max_up_m < 0.05


@pytest.mark.parametrize("plan", [land_at_the_end, rtl_at_the_end])
def test_the_vehicle_never_climbs_after_the_mission_touchdown(plan):
    # Given the same mission, flown from the hover
    f = hovering()
    f.upload(plan(f.fc))
    assert f.fc.command(SetMode(Mode.MISSION)) is CommandResult.ACCEPTED
    assert f.fly(120, until=lambda: f.fc.landed)
    # Then from the touchdown to the disarm the rotors never lift it
    f.max_up_m = -math.inf
    assert f.fly(10, until=lambda: not f.fc.armed)
    assert f.max_up_m < 0.05
