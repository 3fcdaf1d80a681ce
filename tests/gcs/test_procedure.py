"""The mission's flight procedure (gcs.procedure): one sequence for quadsitl simulate and the gcs."""

from fc.contracts.modes import Mode
from gcs.procedure import Action, FlightProcedure, Observation, Phase, Plan

GROUND = dict(armed=False, mode=Mode.HOLD, landed=True, prearm_ok=False)


def obs(t_s, **kw):
    return Observation(t_s, **{**GROUND, **kw})


def test_it_waits_on_the_ground_until_the_prearm_checks_pass_then_arms_and_takes_off():
    p = FlightProcedure(Plan(2.5, 10.0))
    assert p.next(obs(0.0)) == () and p.phase is Phase.GROUND
    assert p.next(obs(1.0, prearm_ok=True)) == (Action.ARM, Action.TAKEOFF)
    assert p.phase is Phase.CLIMB and not p.started


def test_after_the_prearm_timeout_it_arms_anyway_so_the_fc_says_why_not():
    p = FlightProcedure(Plan(2.5, 10.0, prearm_timeout_s=10.0))
    assert p.next(obs(9.99)) == ()
    assert p.next(obs(10.0)) == (Action.ARM, Action.TAKEOFF)


def climbing(plan=None):
    p = FlightProcedure(plan or Plan(2.5, 10.0, takeoff_tol_m=0.1))
    p.next(obs(1.0, prearm_ok=True))
    return p


def test_hold_in_the_air_completes_the_takeoff_only_after_takeoff_was_seen():
    p = climbing()
    assert p.next(obs(1.1, armed=True, mode=Mode.HOLD, landed=False)) == ()  # a stale Hold from before the takeoff
    assert p.next(obs(1.2, armed=True, mode=Mode.TAKEOFF, landed=False)) == ()
    assert p.next(obs(3.0, armed=True, mode=Mode.HOLD, landed=True)) == ()  # still on the ground
    assert p.next(obs(4.0, armed=True, mode=Mode.HOLD, landed=False)) == (Action.START_MISSION,)
    assert p.phase is Phase.MISSION and p.t_start_s == 4.0 and p.mission_time_s(6.5) == 2.5


def test_the_observed_height_within_the_tolerance_completes_the_takeoff():
    p = climbing()
    assert p.next(obs(2.0, armed=True, mode=None, landed=False, height_error_m=0.1)) == ()  # not strictly below
    assert p.next(obs(2.1, armed=True, mode=None, landed=False, height_error_m=-0.09)) == (Action.START_MISSION,)


def test_a_takeoff_not_complete_by_the_deadline_aborts():
    p = climbing(Plan(2.5, 10.0, takeoff_deadline_s=120.0))
    assert p.next(obs(120.0, armed=True, mode=Mode.TAKEOFF, landed=False)) == ()
    assert p.next(obs(120.01, armed=True, mode=Mode.TAKEOFF, landed=False)) == (Action.ABORT,)
    assert p.phase is Phase.TIMED_OUT and not p.started and p.next(obs(200.0)) == ()


def test_it_lands_at_the_duration_and_is_done_once_disarmed_on_the_ground():
    p = climbing()
    p.next(obs(1.2, armed=True, mode=Mode.TAKEOFF, landed=False))
    p.next(obs(5.0, armed=True, mode=Mode.HOLD, landed=False))
    assert p.next(obs(14.99, armed=True, mode=Mode.FOLLOW_TARGET, landed=False)) == ()
    assert p.next(obs(15.0, armed=True, mode=Mode.FOLLOW_TARGET, landed=False)) == (Action.LAND,)
    assert p.phase is Phase.LANDING
    assert p.next(obs(20.0, armed=True, mode=Mode.LAND, landed=True)) == () and p.phase is Phase.LANDING
    assert p.next(obs(21.0, armed=False, mode=Mode.LAND, landed=True)) == () and p.phase is Phase.DONE
