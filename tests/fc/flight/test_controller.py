"""FlightController: arming rules, PX4 modes, takeoff/hold/land/RTL/follow-target, refusals change nothing."""

import math

import pytest

from fc.config.tree import load_config
from fc.contracts.modes import CommandResult, LandedState, Mode
from fc.contracts.types import Obstacle, WorldSnapshot
from fc.flight.commands import Arm, Disarm, Land, Reposition, ReturnToLaunch, SetMode, Takeoff
from fc.flight.controller import FlightController
from fc.flight.events import SEV_CRITICAL
from fc.flight.failsafe import FailsafeReason
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant


class Rig:
    """A FlightController flying the plant in process, on the ground at the origin."""

    def __init__(self, **overrides):
        cfg = load_config(overrides=overrides or None)
        self.fc = FlightController(cfg)
        self.sim = InProcessSim(Plant(load_profile("paper")), control_hz=cfg.control_rate_hz)
        self.world = None
        self.step()
        self.fly(5, until=self.fc.prearm_ok)  # the land detector confirms the ground first

    def step(self, n=1):
        for _ in range(n):
            out = self.fc.step(self.sim.state(), self.world)
            self.sim.advance(out)
        return out

    def fly(self, seconds, until=None):
        for _ in range(round(seconds * 500)):
            self.step()
            if until is not None and until():
                return True
        return until is None

    @property
    def p(self):
        return self.sim.state().p_ned_m


def airborne(alt=5.0):
    rig = Rig()
    assert rig.fc.command(Arm()) is CommandResult.ACCEPTED
    assert rig.fc.command(Takeoff(alt)) is CommandResult.ACCEPTED
    assert rig.fly(30, until=lambda: rig.fc.mode is Mode.HOLD)
    return rig


def test_disarmed_controller_outputs_zero_motors():
    rig = Rig()
    out = rig.step()
    assert out.actuators.motors == (0.0, 0.0, 0.0, 0.0) and not out.actuators.armed


def test_arm_is_refused_before_any_state():
    fc = FlightController(load_config())
    assert fc.command(Arm()) is CommandResult.DENIED
    assert not fc.armed


def test_arm_is_refused_until_the_ground_is_confirmed_and_while_falling():
    # Given a fresh controller (e.g. restarted in flight) whose vehicle is falling
    cfg = load_config()
    fc = FlightController(cfg)
    sim = InProcessSim(Plant(load_profile("paper"), p_ned_m=(0.0, 0.0, -20.0)), control_hz=cfg.control_rate_hz)
    for _ in range(250):
        sim.advance(fc.step(sim.state()))
    # Then arming is refused in the air
    assert fc.command(Arm()) is CommandResult.DENIED and not fc.landed
    # and accepted once it rests on the ground for the detection time
    for _ in range(5 * 500):
        sim.advance(fc.step(sim.state()))
    assert fc.landed and fc.command(Arm()) is CommandResult.ACCEPTED


def test_armed_on_the_ground_idles_and_disarms_if_no_takeoff():
    rig = Rig()
    assert rig.fc.command(Arm()) is CommandResult.ACCEPTED
    out = rig.step()
    assert out.actuators.motors == (0.1,) * 4  # idle
    assert rig.fc.landed_state() is LandedState.ON_GROUND
    rig.fly(11)
    assert not rig.fc.armed  # COM_DISARM_PRFLT


def test_takeoff_reaches_the_altitude_then_holds():
    rig = airborne(5.0)
    assert rig.p[2] == pytest.approx(-5.0, abs=0.3)
    assert rig.fc.landed_state() is LandedState.IN_AIR
    rig.fly(5)
    assert math.dist(rig.p, (0.0, 0.0, -5.0)) < 0.1
    texts = [t for _, t in rig.fc.events]
    assert "Takeoff complete" in texts


def test_disarm_in_the_air_is_refused_unless_forced():
    rig = airborne()
    assert rig.fc.command(Disarm()) is CommandResult.DENIED
    assert rig.fc.armed and rig.fc.mode is Mode.HOLD
    assert rig.fc.command(Disarm(force=True)) is CommandResult.ACCEPTED
    assert not rig.fc.armed


def test_takeoff_in_the_air_is_refused_and_changes_nothing():
    rig = airborne()
    assert rig.fc.command(Takeoff(20.0)) is CommandResult.DENIED
    assert rig.fc.mode is Mode.HOLD


@pytest.mark.parametrize("alt", [math.nan, math.inf, -math.inf, 1e6, 1e38])
def test_bad_takeoff_altitude_is_refused(alt):
    rig = Rig()
    rig.fc.command(Arm())
    assert rig.fc.command(Takeoff(alt)) is CommandResult.DENIED
    assert rig.fc.mode is Mode.HOLD
    assert not any("takeoff altitude" in t for _, t in rig.fc.events)


@pytest.mark.parametrize("alt", [-3.0, 0.0, 1.0])
def test_a_takeoff_below_the_minimum_climbs_to_mis_takeoff_alt_and_warns(alt):
    # Given an armed vehicle on the ground (MIS_TAKEOFF_ALT 2.5 m)
    rig = Rig()
    assert rig.fc.command(Arm()) is CommandResult.ACCEPTED
    # When it is asked to take off below the minimum (PX4: max(the request, MIS_TAKEOFF_ALT))
    assert rig.fc.command(Takeoff(alt)) is CommandResult.ACCEPTED
    # Then PX4's warning is sent, and it climbs to MIS_TAKEOFF_ALT and holds there
    assert (SEV_CRITICAL, "Using minimum takeoff altitude: 2.50 m") in rig.fc.events
    assert rig.fly(30, until=lambda: rig.fc.mode is Mode.HOLD)
    rig.fly(3)
    assert math.dist(rig.p, (0.0, 0.0, -2.5)) < 0.1


def test_a_takeoff_just_below_the_minimum_climbs_to_it_without_a_warning():
    rig = Rig()
    assert rig.fc.command(Arm()) is CommandResult.ACCEPTED
    assert rig.fc.command(Takeoff(2.45)) is CommandResult.ACCEPTED  # within PX4's 0.1 m: no complaint
    assert not any("takeoff altitude" in t for _, t in rig.fc.events)
    assert rig.fc.takeoff.target_ned_m[2] == pytest.approx(-2.5)


def test_land_touches_down_and_disarms():
    rig = airborne()
    assert rig.fc.command(Land()) is CommandResult.ACCEPTED
    assert rig.fc.landed_state() is LandedState.LANDING
    assert rig.fly(30, until=lambda: not rig.fc.armed)
    assert rig.p[2] == pytest.approx(0.0, abs=0.01)
    assert rig.fc.landed


def test_reposition_flies_there_and_holds():
    rig = airborne()
    assert rig.fc.command(Reposition((6.0, -4.0, -7.0))) is CommandResult.ACCEPTED
    rig.fly(20)
    assert math.dist(rig.p, (6.0, -4.0, -7.0)) < 0.2


def test_reposition_with_nan_is_refused_and_changes_nothing():
    rig = airborne()
    rig.fly(5)
    assert rig.fc.command(Reposition((math.nan, 0.0, -5.0))) is CommandResult.DENIED
    rig.fly(2)
    assert math.dist(rig.p, (0.0, 0.0, -5.0)) < 0.2


def test_return_to_launch_comes_home_and_lands():
    rig = airborne()
    rig.fc.command(Reposition((15.0, 10.0, -5.0)))
    rig.fly(20)
    assert rig.fc.command(ReturnToLaunch()) is CommandResult.ACCEPTED
    assert rig.fly(120, until=lambda: not rig.fc.armed)
    assert math.hypot(rig.p[0], rig.p[1]) < 1.0 and rig.p[2] == pytest.approx(0.0, abs=0.01)


def test_rtl_without_home_is_refused():
    rig = Rig()
    assert rig.fc.command(ReturnToLaunch()) is CommandResult.DENIED
    assert rig.fc.mode is Mode.HOLD


def test_mission_and_offboard_are_refused_without_a_plan():
    rig = airborne()
    for mode in (Mode.MISSION, Mode.OFFBOARD):
        assert rig.fc.command(SetMode(mode)) is CommandResult.DENIED
        assert rig.fc.mode is Mode.HOLD


def test_follow_target_tracks_a_moving_target():
    rig = airborne()
    rig.fc.command(SetMode(Mode.FOLLOW_TARGET))
    for k in range(30 * 500):
        t = k / 500
        rig.world = WorldSnapshot(t, Obstacle("target", (5.0 + 0.5 * t, 0.0, -5.0), (0.5, 0.0, 0.0)))
        rig.step()
    assert math.dist(rig.p, rig.world.target.p_ned_m) < 0.3


def test_target_loss_holds_and_its_return_resumes():
    rig = airborne()
    rig.fc.command(SetMode(Mode.FOLLOW_TARGET))
    rig.world = WorldSnapshot(0.0, Obstacle("target", (5.0, 0.0, -5.0)))
    rig.fly(2)
    rig.world = WorldSnapshot(2.0, None)
    rig.step()
    assert rig.fc.mode is Mode.HOLD
    assert "Target lost: holding" in [t for _, t in rig.fc.events]
    rig.world = WorldSnapshot(3.0, Obstacle("target", (5.0, 0.0, -5.0)))
    rig.step()
    assert rig.fc.mode is Mode.FOLLOW_TARGET
    rig.fly(20)
    assert math.dist(rig.p, (5.0, 0.0, -5.0)) < 0.2


def test_an_explicit_mode_change_cancels_the_resume():
    rig = airborne()
    rig.fc.command(SetMode(Mode.FOLLOW_TARGET))
    rig.world = WorldSnapshot(0.0, Obstacle("target", (5.0, 0.0, -5.0)))
    rig.step()
    rig.world = None
    rig.step()  # followed, then lost: hold with resume
    assert rig.fc.mode is Mode.HOLD and rig.fc.hold.watching
    rig.fc.command(SetMode(Mode.HOLD))
    rig.world = WorldSnapshot(0.0, Obstacle("target", (5.0, 0.0, -5.0)))
    rig.step()
    assert rig.fc.mode is Mode.HOLD


def test_follow_target_without_a_target_waits_holding_and_follows_when_one_comes():
    # Given a hovering vehicle switched to Follow-target before any target exists (MAVSDK's start() first)
    rig = airborne()
    hover = rig.p
    assert rig.fc.command(SetMode(Mode.FOLLOW_TARGET)) is CommandResult.ACCEPTED
    # When no target comes for 5 s (longer than FT_LOSS_T)
    rig.fly(5)
    # Then it stays in Follow-target, holding where the mode began, with no loss told
    assert rig.fc.mode is Mode.FOLLOW_TARGET and rig.fc.failsafe is None
    assert math.dist(rig.p, hover) < 0.1
    assert not any("Target lost" in t for _, t in rig.fc.events)
    # And when a target comes, it follows it
    for k in range(15 * 500):
        rig.world = WorldSnapshot(k / 500, Obstacle("target", (5.0, 2.0, -6.0)))
        rig.step()
    assert rig.fc.mode is Mode.FOLLOW_TARGET and math.dist(rig.p, (5.0, 2.0, -6.0)) < 0.2


def test_a_target_lost_while_waiting_for_it_keeps_waiting_a_followed_one_lost_holds():
    # Given Follow-target waiting (no target yet): an outdated MAVLink target changes nothing
    rig = airborne()
    rig.fc.set_external_target(Obstacle("follow_target", (5.0, 0.0, -5.0)))
    rig.fly(2)  # older than FT_LOSS_T (1 s)
    rig.fc.command(SetMode(Mode.FOLLOW_TARGET))
    rig.fly(2)
    assert rig.fc.mode is Mode.FOLLOW_TARGET
    # When a fresh MAVLink target comes and then stops coming
    rig.fc.set_external_target(Obstacle("follow_target", (3.0, 0.0, -12.0)))
    rig.step()
    rig.fly(2)
    # Then the loss of a followed target is TARGET_LOST: Hold, watching for it
    assert rig.fc.mode is Mode.HOLD and rig.fc.hold.watching
    assert "Target lost: holding" in [t for _, t in rig.fc.events]


def test_hold_avoids_an_obstacle_drifting_onto_it():
    rig = airborne()
    for k in range(20 * 500):
        t = k / 500
        # a 1 m sphere moving North through the hold point at 0.5 m/s
        rig.world = WorldSnapshot(t, None, (Obstacle("o", (-5.0 + 0.5 * t, 0.0, -5.0), (0.5, 0.0, 0.0), 1.0),))
        rig.step()
        o = rig.world.obstacles[0]
        assert math.dist(rig.p, o.p_ned_m) - 1.0 - 0.4 > 0.0


def test_px4_custom_modes():
    assert Mode.FOLLOW_TARGET.custom_mode == 134479872
    assert Mode.HOLD.custom_mode == 50593792
    assert Mode.OFFBOARD.custom_mode == 393216
    assert Mode.from_custom_mode(Mode.RTL.custom_mode) is Mode.RTL
    assert Mode.from_px4(4, 0) is Mode.HOLD and Mode.from_px4(1, 0) is None


def test_gcs_loss_holds_then_takes_the_configured_action():
    rig = Rig(failsafe={"gcs_loss_action": "rtl", "action_delay_s": 2.0})
    rig.fc.command(Arm())
    rig.fc.command(Takeoff(5.0))
    rig.fly(30, until=lambda: rig.fc.mode is Mode.HOLD)
    rig.fc.command(Reposition((10.0, 0.0, -5.0)))
    rig.fly(5)
    rig.fc.gcs_link_lost()
    assert rig.fc.mode is Mode.HOLD and rig.fc.failsafe is FailsafeReason.GCS_LINK_LOST
    rig.fly(1.5)
    assert rig.fc.mode is Mode.HOLD  # COM_FAIL_ACT_T: hold first
    rig.fly(1.0)
    assert rig.fc.mode is Mode.RTL
    rig.fc.gcs_link_regained()
    assert rig.fc.failsafe is None and rig.fc.mode is Mode.RTL


def test_gcs_loss_on_the_ground_or_when_off_does_nothing():
    rig = Rig(failsafe={"gcs_loss_action": "off"})
    rig.fc.command(Arm())
    rig.fc.command(Takeoff(5.0))
    rig.fly(30, until=lambda: rig.fc.mode is Mode.HOLD)
    rig.fc.gcs_link_lost()
    assert rig.fc.failsafe is None
    ground = Rig()
    ground.fc.command(Arm())
    ground.fc.gcs_link_lost()
    assert ground.fc.failsafe is None and ground.fc.mode is Mode.HOLD


def test_offboard_loss_action_is_configurable():
    from fc.contracts.types import OffboardSetpoint

    rig = Rig(failsafe={"offboard_loss_action": "land"})
    rig.fc.command(Arm())
    rig.fc.command(Takeoff(5.0))
    rig.fly(30, until=lambda: rig.fc.mode is Mode.HOLD)
    rig.fc.set_offboard_setpoint(OffboardSetpoint(p_ned_m=(0.0, 0.0, -5.0)))
    assert rig.fc.command(SetMode(Mode.OFFBOARD)) is CommandResult.ACCEPTED
    rig.fly(1.5)
    assert rig.fc.mode is Mode.LAND and rig.fc.failsafe is FailsafeReason.OFFBOARD_LOST


def test_gcs_loss_action_is_taken_once_even_if_turned_off_meanwhile():
    import dataclasses

    rig = Rig(failsafe={"gcs_loss_action": "land", "action_delay_s": 1.0})
    rig.fc.command(Arm())
    rig.fc.command(Takeoff(5.0))
    rig.fly(30, until=lambda: rig.fc.mode is Mode.HOLD)
    rig.fc.gcs_link_lost()
    cfg = rig.fc.cfg
    rig.fc.reconfigure(dataclasses.replace(cfg, failsafe=dataclasses.replace(cfg.failsafe, gcs_loss_action="off")))
    rig.fc.events.clear()
    rig.fly(2.0)
    # the delay elapsed once: Hold again (turned off), announced once, never repeated
    assert rig.fc.mode is Mode.HOLD and rig.fc.failsafe is FailsafeReason.GCS_LINK_LOST
    assert [t for _, t in rig.fc.events].count("GCS link lost: AUTO.LOITER") == 1
