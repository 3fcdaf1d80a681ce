"""Obstacles of the world snapshot reach the avoidance in every autonomous mode: clear of one on the path."""

import math

import pytest

from fc.config.tree import load_config
from fc.contracts.geometry import ned_to_geodetic
from fc.contracts.modes import CommandResult, Mode
from fc.contracts.types import Obstacle, OffboardSetpoint, WorldSnapshot
from fc.flight.commands import Arm, Land, Reposition, ReturnToLaunch, SetMode, Takeoff
from fc.flight.controller import FlightController
from fc.flight.mission import MissionItem
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant

R_UAV_M = 0.4  # the APF's vehicle radius (ApfConfig.r_uav_m): clearance = |p - c| - r - R_UAV_M
GOAL = (12.0, 0.0, -5.0)  # 12 m North at 5 m: the goal of the horizontal modes
ON_PATH = Obstacle("pillar", (6.0, 0.3, -5.0), (0.0, 0.0, 0.0), 1.0)  # a 1 m sphere 0.3 m off the straight line
HZ = 500


class Rig:
    """A FlightController flying the plant in process; `world` is handed to every step."""

    def __init__(self):
        cfg = load_config(overrides={"nav": {"rtl_alt_m": 5.0}})  # RTL home at 5 m: no 30 m climb first
        self.fc = FlightController(cfg)
        self.sim = InProcessSim(Plant(load_profile("paper")), control_hz=cfg.control_rate_hz)
        self.world: WorldSnapshot | None = None
        self.each = None  # called before every step (e.g. an offboard setpoint stream)
        self.fly(5, until=self.fc.prearm_ok)

    @property
    def p(self):
        return self.sim.state().p_ned_m

    def fly(self, seconds, until=None, obstacle=None):
        """Fly up to `seconds`; returns the smallest clearance to `obstacle` (given to the fc or not)."""
        c_min = math.inf
        for _ in range(round(seconds * HZ)):
            if self.each is not None:
                self.each()
            self.sim.advance(self.fc.step(self.sim.state(), self.world))
            if obstacle is not None:
                c_min = min(c_min, math.dist(self.p, obstacle.p_ned_m) - obstacle.radius_m - R_UAV_M)
            if until is not None and until():
                break
        return c_min


def hover() -> Rig:
    """Airborne at (0, 0, -5) in Hold (a deterministic replay: the compiled cores do not deep-copy)."""
    rig = Rig()
    assert rig.fc.command(Arm()) is CommandResult.ACCEPTED
    assert rig.fc.command(Takeoff(5.0)) is CommandResult.ACCEPTED
    rig.fly(30, until=lambda: rig.fc.mode is Mode.HOLD)
    rig.fly(8)
    assert math.dist(rig.p, (0.0, 0.0, -5.0)) < 0.2
    return rig


@pytest.fixture(scope="module")
def hovering():
    """How to get a rig hovering: one fresh replay per flight."""
    return hover


def world_with(obstacle, target=None):
    return lambda t: WorldSnapshot(t, target, (obstacle,) if obstacle is not None else ())


def compare(start, setup, seconds, obstacle=ON_PATH, target=None, until=None):
    """The same flight twice from `start()` (a fresh rig each), the obstacle in the world or not; the two rigs."""
    out = []
    for given in (obstacle, None):
        rig = start()
        rig.world = world_with(given, target)(rig.sim.t_s)
        setup(rig)
        c = rig.fly(seconds, until=(lambda r=rig: until(r)) if until is not None else None, obstacle=obstacle)
        out.append((c, rig))
    (with_c, with_rig), (without_c, without_rig) = out
    assert without_c < 0.0, f"the obstacle is not on the path (clearance {without_c:.2f} m without it)"
    assert with_c > 0.0, f"collided: clearance {with_c:.2f} m with the obstacle in the world"
    return with_rig, without_rig


def test_takeoff_climbs_around_an_obstacle_above_the_pad():
    def ground():
        rig = Rig()
        assert rig.fc.command(Arm()) is CommandResult.ACCEPTED
        return rig

    over = Obstacle("balcony", (0.3, 0.0, -4.0), (0.0, 0.0, 0.0), 1.0)
    w, wo = compare(ground, lambda r: r.fc.command(Takeoff(8.0)), 40, obstacle=over,
                    until=lambda r: r.fc.mode is Mode.HOLD)
    assert w.fc.mode is Mode.HOLD and wo.fc.mode is Mode.HOLD  # the takeoff completed both ways
    assert w.p[2] < -7.5


def test_hold_goes_around_an_obstacle_on_the_way_to_its_point(hovering):
    w, wo = compare(hovering, lambda r: r.fc.command(Reposition(GOAL)), 30)
    assert w.fc.mode is Mode.HOLD and wo.fc.mode is Mode.HOLD
    assert math.dist(wo.p, GOAL) < 0.5 and math.dist(w.p, GOAL) < 0.5  # and got there past it


def test_mission_goes_around_an_obstacle_on_the_leg(hovering):
    def setup(r):
        o = r.fc.origin
        lat, lon, _ = ned_to_geodetic(GOAL, o.lat_deg, o.lon_deg, o.alt_m)
        r.fc.mission.replace([MissionItem(0, 6, 16, 1, 1, 0.0, 0.0, 0.0, math.nan, round(lat * 1e7), round(lon * 1e7),
                                          5.0)])  # NAV_WAYPOINT, GLOBAL_RELATIVE_ALT_INT, 5 m above home
        assert r.fc.command(SetMode(Mode.MISSION)) is CommandResult.ACCEPTED

    w, wo = compare(hovering, setup, 30)
    assert w.fc.mode is Mode.MISSION and math.dist(w.p, GOAL) < 1.0 and math.dist(wo.p, GOAL) < 1.0


def test_offboard_goes_around_an_obstacle_on_the_way_to_its_setpoint(hovering):
    def setup(r):
        r.each = lambda: r.fc.set_offboard_setpoint(OffboardSetpoint(p_ned_m=GOAL))
        r.each()
        assert r.fc.command(SetMode(Mode.OFFBOARD)) is CommandResult.ACCEPTED

    w, wo = compare(hovering, setup, 30)
    assert w.fc.mode is Mode.OFFBOARD and wo.fc.mode is Mode.OFFBOARD
    assert math.dist(w.p, GOAL) < 0.5


def test_follow_target_goes_around_an_obstacle_between_it_and_the_target(hovering):
    target = Obstacle("target", GOAL)
    w, wo = compare(hovering, lambda r: r.fc.command(SetMode(Mode.FOLLOW_TARGET)), 30, target=target)
    assert w.fc.mode is Mode.FOLLOW_TARGET and wo.fc.mode is Mode.FOLLOW_TARGET
    assert math.dist(w.p, GOAL) < 0.5 and math.dist(wo.p, GOAL) < 0.5


def test_rtl_goes_around_an_obstacle_on_the_way_home(hovering):
    def away():
        rig = hovering()
        rig.fc.command(Reposition(GOAL))
        rig.fly(30)
        assert math.dist(rig.p, GOAL) < 0.3
        return rig

    w, wo = compare(away, lambda r: r.fc.command(ReturnToLaunch()), 60, until=lambda r: not r.fc.armed)
    for r in (w, wo):  # landed at home, with the obstacle and without
        assert not r.fc.armed and math.hypot(*r.p[:2]) < 1.0


def test_land_keeps_clear_of_an_obstacle_below(hovering):
    below = Obstacle("roof", (0.3, 0.0, -2.5), (0.0, 0.0, 0.0), 1.0)  # the land goal is straight down
    w, wo = compare(hovering, lambda r: r.fc.command(Land()), 30, obstacle=below, until=lambda r: not r.fc.armed)
    assert not wo.fc.armed and not w.fc.armed  # landed through where it is without it, beside it with it
    assert math.hypot(*w.p[:2]) > 1.0
