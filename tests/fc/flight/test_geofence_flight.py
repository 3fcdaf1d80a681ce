"""The geofence in flight, in process with the plant: a push out takes GF_ACTION, a target beyond it is not chased."""

import math

import pytest

from fc.config.tree import load_config
from fc.contracts.modes import CommandResult, Mode
from fc.contracts.types import Obstacle, WorldSnapshot
from fc.flight.commands import Arm, ReturnToLaunch, Takeoff
from fc.flight.controller import FlightController
from fc.flight.failsafe import FailsafeReason
from fc.flight.geofence import FenceVerdict
from sim.plant.disturbances import Disturbance, DisturbanceConfig, ForceTorqueStep
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant


class Rig:
    """A FlightController with a fence flying the plant in process (with an optional push), hovering at 5 m."""

    def __init__(self, fence, steps=(), **overrides):
        cfg = load_config(overrides={"fence": fence, **overrides})
        self.fc = FlightController(cfg)
        dist = Disturbance(DisturbanceConfig(steps=steps)) if steps else None
        self.sim = InProcessSim(Plant(load_profile("paper"), dist), control_hz=cfg.control_rate_hz)
        self.world = None
        self.texts = []
        self.fly(5, until=self.fc.prearm_ok)
        assert self.fc.command(Arm()) is CommandResult.ACCEPTED
        assert self.fc.command(Takeoff(5.0)) is CommandResult.ACCEPTED
        assert self.fly(30, until=lambda: self.fc.mode is Mode.HOLD)

    def fly(self, seconds, until=None, each=None):
        for _ in range(round(seconds * 500)):
            self.sim.advance(self.fc.step(self.sim.state(), self.world))
            self.texts += [t for _, t in self.fc.events]
            self.fc.events.clear()
            if each is not None:
                each()
            if until is not None and until():
                return True
        return until is None

    @property
    def p(self):
        return self.sim.state().p_ned_m

    def inside(self):
        return self.fc.geofence.check(self.p, self.fc.home_ned_m) is FenceVerdict.INSIDE


def test_a_push_out_of_the_fence_holds_at_the_nearest_point_inside_and_comes_back():
    # Given a 6 m fence and a 40 N push North from t = 12 s to 15 s (the vehicle hovers at home, 5 m up)
    push = ForceTorqueStep(start_s=12.0, end_s=15.0, force_ned_n=(40.0, 0.0, 0.0))
    rig = Rig({"max_hor_dist_m": 6.0, "margin_m": 1.0}, steps=(push,))
    assert rig.sim.t_s < 12.0 and rig.inside() and rig.fc.failsafe is None
    # When it is pushed out
    assert rig.fly(10, until=lambda: not rig.inside())
    rig.fly(0.1)
    # Then GF_ACTION (Hold) is taken once, through the supervisor, and said as PX4 says it
    assert rig.fc.failsafe is FailsafeReason.GEOFENCE_BREACH and rig.fc.mode is Mode.HOLD
    assert "Geofence breached: AUTO.LOITER" in rig.texts
    hold = rig.fc.hold_ned_m
    assert math.hypot(hold[0], hold[1]) == pytest.approx(5.0, abs=1e-6)
    # and once the push ends it comes back inside, to the hold point, and the flag clears
    assert rig.fly(20, until=lambda: rig.sim.t_s > 15.0 and rig.inside())
    rig.fly(10)
    assert rig.inside() and math.dist(rig.p, hold) < 0.3 and rig.fc.failsafe is None
    assert rig.texts.count("Geofence breached: AUTO.LOITER") == 1


def test_a_follow_target_beyond_the_fence_is_followed_to_the_fence_and_no_further():
    # Given a 10 m box North and a target 30 m North
    rig = Rig({"box_n_min_m": -10.0, "box_n_max_m": 10.0, "margin_m": 1.0})
    target = Obstacle("target", (30.0, 0.0, -5.0), (0.0, 0.0, 0.0), 0.0)
    rig.world = WorldSnapshot(0.0, target)
    rig.fc.switch_mode(Mode.FOLLOW_TARGET)
    # When it follows for 40 s
    north = []
    rig.fly(40, each=lambda: north.append(rig.p[0]))
    # Then it stops 1 m inside the fence, never breaching it
    assert max(north) < 10.0 and abs(rig.p[0] - 9.0) < 0.3
    assert rig.fc.mode is Mode.FOLLOW_TARGET and rig.fc.failsafe is None
    assert not any("Geofence" in t for t in rig.texts)


def test_rtl_returns_below_the_fence_ceiling():
    # Given a 12 m ceiling and RTL_RETURN_ALT 30 m, the vehicle hovering over home at 5 m
    rig = Rig({"max_ver_dist_m": 12.0, "margin_m": 1.0})
    rig.fc.command(ReturnToLaunch())
    tops = []
    rig.fly(60, each=lambda: tops.append(-rig.p[2]))
    # Then the return climbs to the ceiling less the margin (11 m), not to 30 m
    assert rig.fc.rtl.alt_d_m == rig.fc.home_ned_m[2] - 11.0
    assert max(tops) < 12.0 and rig.fc.failsafe is None


@pytest.mark.parametrize(("action", "mode", "text"), [
    ("warn", Mode.HOLD, "Geofence violation: beyond GF_MAX_HOR_DIST"),
    ("land", Mode.LAND, "Geofence breached: AUTO.LAND"),
    ("rtl", Mode.RTL, "Geofence breached: AUTO.RTL"),
    ("none", Mode.HOLD, None),
])
def test_gf_action_decides_what_a_breach_does(action, mode, text):
    push = ForceTorqueStep(start_s=12.0, end_s=15.0, force_ned_n=(40.0, 0.0, 0.0))
    rig = Rig({"max_hor_dist_m": 6.0, "action": action}, steps=(push,))
    assert rig.fly(10, until=lambda: not rig.inside())
    rig.fly(0.1)
    assert rig.fc.mode is mode
    fence_texts = [t for t in rig.texts if t.startswith("Geofence")]
    assert fence_texts == ([text] if text else [])
    flagged = action in ("land", "rtl")
    assert (rig.fc.failsafe is FailsafeReason.GEOFENCE_BREACH) is flagged


def test_a_mission_outside_a_fence_set_after_its_upload_is_denied_at_start():
    import dataclasses

    from fc.contracts.geometry import ned_to_geodetic
    from fc.contracts.mav import mav
    from fc.flight.commands import SetMode
    from fc.flight.mission import MissionItem

    rig = Rig({"max_hor_dist_m": 50.0})
    o = rig.fc.origin
    lat, lon, _ = ned_to_geodetic((30.0, 0.0, 0.0), o.lat_deg, o.lon_deg, o.alt_m)
    item = MissionItem(0, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mav.MAV_CMD_NAV_WAYPOINT, x=round(lat * 1e7),
                       y=round(lon * 1e7), z=5.0)
    assert rig.fc.mission.item_check(item) is None
    rig.fc.mission.replace([item])
    # When the fence shrinks to 20 m after the upload
    cfg = rig.fc.cfg
    rig.fc.reconfigure(dataclasses.replace(cfg, fence=dataclasses.replace(cfg.fence, max_hor_dist_m=20.0)))
    # Then the mission is refused at its start and nothing changes
    assert rig.fc.command(SetMode(Mode.MISSION)) is CommandResult.DENIED
    assert rig.fc.mode is Mode.HOLD and "Mission denied: item 0 outside the geofence" in [t for _, t in rig.fc.events]


def test_a_breach_during_a_gcs_loss_holds_inside_and_the_gcs_loss_action_still_comes():
    # Given the GCS link lost at about 6 s (Hold, RTL after COM_FAIL_ACT_T = 5 s) and a push out at 6.5 s
    push = ForceTorqueStep(start_s=6.5, end_s=8.5, force_ned_n=(40.0, 0.0, 0.0))
    rig = Rig({"max_hor_dist_m": 6.0}, steps=(push,), failsafe={"gcs_loss_action": "rtl"})
    assert rig.sim.t_s < 6.5
    rig.fc.gcs_link_lost()
    lost_at = rig.sim.t_s
    assert rig.fly(10, until=lambda: not rig.inside())
    rig.fly(0.1)
    # Then the breach holds inside, the GCS loss stays the failsafe in effect and its RTL follows on time
    assert rig.fc.mode is Mode.HOLD and "Geofence breached: AUTO.LOITER" in rig.texts
    assert rig.fc.failsafe is FailsafeReason.GCS_LINK_LOST
    assert rig.fly(10, until=lambda: rig.fc.mode is Mode.RTL)
    assert rig.sim.t_s - lost_at == pytest.approx(5.0, abs=0.01)


def test_a_breach_while_returning_keeps_the_return():
    # Given RTL (climbing to 30 m over home) and a push out of a 6 m fence on the way up
    push = ForceTorqueStep(start_s=7.0, end_s=9.0, force_ned_n=(40.0, 0.0, 0.0))
    rig = Rig({"max_hor_dist_m": 6.0}, steps=(push,))
    assert rig.sim.t_s < 7.0 and rig.fc.command(ReturnToLaunch()) is CommandResult.ACCEPTED
    assert rig.fly(10, until=lambda: not rig.inside())
    rig.fly(0.1)
    # Then it keeps returning (home is inside), and says so
    assert rig.fc.mode is Mode.RTL and "Geofence violation: beyond GF_MAX_HOR_DIST" in rig.texts
    assert rig.fly(30, until=rig.inside)
