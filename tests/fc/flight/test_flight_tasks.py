"""The flight tasks one per mode: each mode has a task, hand-overs start from the last goal, RTL's phases in order."""


from fc.config.tree import load_config
from fc.contracts.modes import Mode
from fc.contracts.types import VehicleState
from fc.flight.context import Goal
from fc.flight.controller import FlightController
from fc.flight.tasks import HoldTask, RtlPhase, RtlTask, TakeoffTask


def state(p, t_s=0.0):
    return VehicleState(t_s, p, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def controller(p=(0.0, 0.0, -5.0)):
    fc = FlightController(load_config(overrides={"nav": {"rtl_alt_m": 10.0}}))
    fc.last_state = state(p)
    fc.home_ned_m = (0.0, 0.0, 0.0)
    return fc


def test_every_mode_has_a_task():
    assert set(controller()._tasks) == set(Mode)


def test_a_commanded_switch_holds_where_the_vehicle_is():
    fc = controller((3.0, 4.0, -5.0))
    fc.switch_mode(Mode.HOLD)
    goal = fc.hold.update(fc.last_state, None)
    assert goal == Goal((3.0, 4.0, -5.0), (0.0, 0.0, 0.0), fc.cfg.nav.k_goto_1_s)


def test_a_finished_takeoff_hands_its_goal_to_hold():
    # Given a takeoff to 5 m started at the origin, the vehicle within the tolerance of the target
    fc = controller((0.0, 0.0, 0.0))
    fc.armed = True
    fc.switch_mode(Mode.TAKEOFF)
    fc.takeoff.start(5.0)
    near = state((0.2, 0.1, -5.0 + 0.5 * fc.cfg.nav.takeoff_tol_m))
    # When the task updates
    goal = fc._task.update(near, None)
    # Then Hold holds the takeoff's target, not where the vehicle drifted
    assert fc.mode is Mode.HOLD and isinstance(fc._task, HoldTask)
    assert fc.hold.p_ned_m == goal.p_ned_m == (0.0, 0.0, -5.0)
    texts = [t for _, t in fc.events]
    assert texts.index("Mode AUTO.LOITER") < texts.index("Takeoff complete")


def test_switching_to_the_active_mode_restarts_only_hold():
    fc = controller()
    fc.switch_mode(Mode.LAND)
    fc.events.clear()
    fc.switch_mode(Mode.LAND)
    assert not fc.events
    fc.switch_mode(Mode.HOLD)
    fc.last_state = state((1.0, 0.0, -5.0))
    fc.switch_mode(Mode.HOLD)
    assert fc.hold.p_ned_m == (1.0, 0.0, -5.0)


def test_rtl_climbs_returns_then_lands_in_phase_order():
    fc = controller((20.0, 0.0, -5.0))
    rtl = RtlTask(fc)
    rtl.activate(None, fc.last_state)
    assert rtl.phase is RtlPhase.PLAN
    climb = rtl.goal((20.0, 0.0, -5.0))
    assert rtl.phase is RtlPhase.RETURN and climb.p_ned_m == (20.0, 0.0, -10.0)
    home = rtl.goal((20.0, 0.0, -10.0))
    assert rtl.phase is RtlPhase.RETURN and home.p_ned_m == (0.0, 0.0, -10.0)
    land = rtl.goal((0.1, 0.0, -10.0))
    assert rtl.phase is RtlPhase.LAND and land.p_ned_m == (0.0, 0.0, 0.0)
    assert land.v_ned_m_s == (0.0, 0.0, fc.cfg.nav.land_speed_m_s)
    assert "RTL: landing" in [t for _, t in fc.events]


def test_rtl_above_the_return_altitude_keeps_its_height():
    fc = controller((20.0, 0.0, -30.0))
    rtl = RtlTask(fc)
    assert rtl.goal((20.0, 0.0, -30.0)).p_ned_m == (0.0, 0.0, -30.0)


def test_takeoff_target_is_above_home_from_where_the_vehicle_is():
    fc = controller((2.0, -1.0, -0.1))
    fc.home_ned_m = (0.0, 0.0, -0.1)
    task = TakeoffTask(fc)
    task.start(5.0)
    assert task.target_ned_m == (2.0, -1.0, -5.1) and fc.takeoff_alt_m == 5.0
