"""Mission items: validation of what MAVSDK / QGC send, and the runner flying takeoff, waypoints, loiter, land."""

from __future__ import annotations

import math
import os

import pytest

from fc.contracts.geometry import geodetic_to_ned, ned_to_geodetic
from fc.estimation.estimator import HomeOrigin
from fc.flight.mission import (
    ITEM_FIELDS,
    Frame,
    MissionCommand,
    MissionItem,
    MissionResult,
    MissionRunner,
    MissionState,
    MissionStep,
    MissionType,
    NavAction,
    land_start_seq,
    validate_item,
)

NAN = math.nan
HOME = HomeOrigin()  # the local origin; home is at the origin unless a test says otherwise
WP, LOITER, RTL, LAND, TAKEOFF, SPEED = 16, 19, 20, 21, 22, 178
REL_INT, ABS_INT, REL, ABS, MIS = 6, 5, 3, 0, 2


def geo(lat: float, lon: float, alt: float) -> tuple[float, float, float]:
    return geodetic_to_ned(lat, lon, alt, HOME.lat_deg, HOME.lon_deg, HOME.alt_m)


def latlon_e7(n: float, e: float) -> tuple[int, int]:
    lat, lon, _ = ned_to_geodetic((n, e, 0.0), HOME.lat_deg, HOME.lon_deg, HOME.alt_m)
    return round(lat * 1e7), round(lon * 1e7)


def item(seq: int, command: int, n: float = 0.0, e: float = 0.0, z: float = 10.0, *, frame: int = REL_INT,
         p1: float = 0.0, p2: float = 0.0, p3: float = 0.0, p4: float = NAN, here: bool = False,
         autocontinue: int = 1) -> MissionItem:
    x, y = (0, 0) if here else latlon_e7(n, e)
    return MissionItem(seq, frame, command, int(seq == 0), autocontinue, p1, p2, p3, p4, x, y, z)


def runner(items: list[MissionItem], home_alt: float = HOME.alt_m, r: float = 1.0, r_alt: float | None = None):
    return MissionRunner(items, home_alt, geo, r, alt_acceptance_m=r_alt)


def hdist(p, q) -> float:
    return math.hypot(p[0] - q[0], p[1] - q[1])


class Kinematic:
    """A point vehicle that flies straight to the runner's goal at a fixed speed; landed on z >= 0."""

    def __init__(self, p=(0.0, 0.0, 0.0), speed_m_s: float = 4.0, dt_s: float = 0.1):
        self.p = p
        self.speed = speed_m_s
        self.dt = dt_s
        self.log: list[tuple[float, tuple[float, float, float], MissionStep]] = []

    @property
    def landed(self) -> bool:
        return self.p[2] >= 0.0

    def fly(self, run: MissionRunner, t_end_s: float = 600.0) -> MissionStep:
        t = 0.0
        while t < t_end_s:
            step = run.update(t, self.p, self.landed)
            self.log.append((t, self.p, step))
            if step.finished:
                return step
            goal = step.p_ned_m
            if step.action is NavAction.RTL:
                goal = (0.0, 0.0, 0.0) if hdist(self.p, (0.0, 0.0)) < 0.5 else (0.0, 0.0, self.p[2])
            if goal is not None and step.action is not NavAction.IDLE:
                d = [g - c for g, c in zip(goal, self.p)]
                dist = math.sqrt(sum(v * v for v in d))
                k = 1.0 if dist <= self.speed * self.dt else self.speed * self.dt / dist
                self.p = tuple(c + k * v for c, v in zip(self.p, d))
            t = round(t + self.dt, 9)
        raise AssertionError("mission did not finish")

    def reached(self) -> list[int]:
        return [seq for _, _, s in self.log for seq in s.reached]

    def when_reached(self, seq: int) -> tuple[float, tuple[float, float, float]]:
        return next((t, p) for t, p, s in self.log if seq in s.reached)


# ---------------------------------------------------------------------- the item type and the enums
def test_item_equality_treats_nan_as_equal_so_a_download_equals_its_upload():
    a = item(0, WP, 10, 0)
    b = MissionItem.from_fields(a)
    assert a == b and hash(a) == hash(b)
    assert a != item(0, WP, 10, 0, p4=0.0)


def test_item_fields_are_the_mission_item_int_fields_in_order():
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink.dialects.v20 import common as mavlink2

    wire = mavlink2.MAVLink_mission_item_int_message.fieldnames
    assert ["target_system", "target_component", *ITEM_FIELDS] == wire
    assert item(3, WP, 5, 5).to_fields()["seq"] == 3


def test_enums_carry_the_mavlink_values():
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink.dialects.v20 import common as mavlink2

    for prefix, enum_cls in (("MAV_MISSION_", MissionResult), ("MISSION_STATE_", MissionState),
                             ("MAV_MISSION_TYPE_", MissionType), ("MAV_FRAME_", Frame), ("MAV_CMD_", MissionCommand)):
        for member in enum_cls:
            assert getattr(mavlink2, prefix + member.name) == member.value, member


# ---------------------------------------------------------------------- validation
E7 = latlon_e7(10.0, 5.0)
ACCEPTED_ITEMS = {
    # MAVSDK mission_raw integration test: frame 6, hold 1, acceptance 1, pass radius 1, yaw NaN
    "mavsdk raw waypoint": MissionItem(0, REL_INT, WP, 1, 1, 1.0, 1.0, 1.0, NAN, *E7, 5.0),
    # ... interleaved with DO_CHANGE_SPEED in frame MISSION, z NaN
    "mavsdk raw change speed": MissionItem(1, MIS, SPEED, 0, 1, 1.0, 4.0, -1.0, 0.0, 0, 0, NAN),
    # MAVSDK Mission plugin: hold 0.5, acceptance 1, pass 0, yaw NaN; RTL with NaN params in frame MISSION
    "mavsdk waypoint": MissionItem(0, REL_INT, WP, 1, 1, 0.5, 1.0, 0.0, NAN, *E7, 10.0),
    "mavsdk rtl": MissionItem(5, MIS, RTL, 0, 1, NAN, NAN, NAN, NAN, 0, 0, 0.0),
    # QGC: MISSION_ITEM_INT in frame 3 with degE7, takeoff yaw null -> NaN; RTL all zeros in frame MISSION
    "qgc takeoff": MissionItem(0, REL, TAKEOFF, 1, 1, 0.0, 0.0, 0.0, NAN, *E7, 10.0),
    "qgc rtl": MissionItem(3, MIS, RTL, 0, 1, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0),
    "land here": MissionItem(2, REL_INT, LAND, 0, 1, 0.0, 0.0, 0.0, NAN, 0, 0, 0.0),
    "land at a point, ground unknown": MissionItem(2, REL_INT, LAND, 0, 1, NAN, 1.0, NAN, 90.0, *E7, NAN),
    "takeoff here": MissionItem(0, REL_INT, TAKEOFF, 1, 1, NAN, NAN, NAN, NAN, 0, 0, 10.0),
    "loiter time amsl": MissionItem(1, ABS_INT, LOITER, 0, 1, 5.0, 0.0, 0.0, 0.0, *E7, 500.0),
    "waypoint global frame 0": MissionItem(1, ABS, WP, 0, 1, 0.0, 0.0, 0.0, 0.0, *E7, 500.0),
    "change speed back to default": MissionItem(1, MIS, SPEED, 0, 1, 0.0, -2.0, NAN, NAN, 0, 0, 0.0),
}


@pytest.mark.parametrize("it", ACCEPTED_ITEMS.values(), ids=ACCEPTED_ITEMS.keys())
def test_what_mavsdk_and_qgc_send_is_accepted(it):
    assert validate_item(it) is None


def _wp(**kw) -> MissionItem:
    base = dict(seq=0, frame=REL_INT, command=WP, current=1, autocontinue=1, param1=0.0, param2=0.0, param3=0.0,
                param4=NAN, x=E7[0], y=E7[1], z=10.0)
    base.update(kw)
    return MissionItem(**base)


R = MissionResult
REFUSED_ITEMS = {
    "NaN latitude": (_wp(x=NAN), R.INVALID_PARAM5_X),
    "NaN altitude": (_wp(z=NAN), R.INVALID_PARAM7),
    "infinite altitude": (_wp(z=math.inf), R.INVALID_PARAM7),
    "latitude 91 deg": (_wp(x=910_000_000), R.INVALID_PARAM5_X),
    "longitude -181 deg": (_wp(y=-1_810_000_000), R.INVALID_PARAM6_Y),
    "fractional degE7": (_wp(y=85455940.5), R.INVALID_PARAM6_Y),
    "waypoint at null island": (_wp(x=0, y=0), R.INVALID_PARAM5_X),
    "negative hold": (_wp(param1=-1.0), R.INVALID_PARAM1),
    "NaN hold": (_wp(param1=NAN), R.INVALID_PARAM1),
    "negative acceptance": (_wp(param2=-0.5), R.INVALID_PARAM2),
    "infinite pass radius": (_wp(param3=math.inf), R.INVALID_PARAM3),
    "infinite yaw": (_wp(param4=-math.inf), R.INVALID_PARAM4),
    "loiter unlimited": (_wp(command=17), R.UNSUPPORTED),
    "user command": (_wp(command=31000), R.UNSUPPORTED),
    "LOCAL_NED frame": (_wp(frame=1), R.UNSUPPORTED_FRAME),
    "terrain frame": (_wp(frame=10), R.UNSUPPORTED_FRAME),
    "waypoint in MISSION frame": (_wp(frame=MIS), R.UNSUPPORTED_FRAME),
    "change speed in a global frame": (_wp(command=SPEED, param1=1.0, param2=3.0, x=0, y=0, z=NAN),
                                       R.UNSUPPORTED_FRAME),
    "rtl with a value in a reserved slot": (_wp(command=RTL, param1=5.0), R.INVALID_PARAM1),
    "land requiring precision landing": (_wp(command=LAND, param2=2.0), R.INVALID_PARAM2),
    "takeoff without altitude": (_wp(command=TAKEOFF, z=NAN), R.INVALID_PARAM7),
    "current flag 2": (_wp(current=2), R.INVALID),
    "change speed of NaN type": (_wp(frame=MIS, command=SPEED, param1=NAN, param2=3.0, x=0, y=0), R.INVALID_PARAM1),
    "change speed to -5 m/s": (_wp(frame=MIS, command=SPEED, param1=1.0, param2=-5.0, x=0, y=0), R.INVALID_PARAM2),
    "change speed with x": (_wp(frame=MIS, command=SPEED, param1=1.0, param2=3.0, x=1, y=0), R.INVALID_PARAM5_X),
    "change speed with z": (_wp(frame=MIS, command=SPEED, param1=1.0, param2=3.0, x=0, y=0, z=3.0), R.INVALID_PARAM7),
}


@pytest.mark.parametrize(("it", "result"), REFUSED_ITEMS.values(), ids=REFUSED_ITEMS.keys())
def test_bad_items_get_the_matching_mission_result(it, result):
    assert validate_item(it) is result


# ---------------------------------------------------------------------- the runner
def test_takeoff_four_waypoints_and_land_are_reached_in_order_and_the_mission_completes():
    # GIVEN takeoff to 10 m, four waypoints with their own acceptance radius and hold time, land here
    items = [
        item(0, TAKEOFF, here=True, z=10.0),
        item(1, WP, 20, 0, 10.0, p1=2.0, p2=1.0),
        item(2, WP, 20, 20, 10.0, p1=0.0, p2=3.0),
        item(3, WP, 0, 20, 15.0, p1=1.0, p2=0.0),  # 0: the default radius (1 m)
        item(4, WP, 0, 0, 10.0, p1=0.0, p2=2.0),
        item(5, LAND, here=True, z=0.0),
    ]
    run = runner(items, r=1.0, r_alt=0.5)
    vehicle = Kinematic()
    # WHEN a vehicle flies every step's goal
    last = vehicle.fly(run)
    # THEN every item is reached once, in order, and the last step says COMPLETE, on the ground
    assert vehicle.reached() == [0, 1, 2, 3, 4, 5]
    assert last.finished and last.state is MissionState.COMPLETE and last.action is NavAction.IDLE
    assert run.finished and run.current_seq == 5
    assert all(s.state is MissionState.ACTIVE for _, _, s in vehicle.log[:-1])
    _, p_wp4 = vehicle.when_reached(4)  # "land here": where item 5 became current, inside item 4's 2 m
    assert hdist(vehicle.p, p_wp4) < 1e-9 and vehicle.landed and hdist(p_wp4, (0.0, 0.0)) <= 2.0
    # the takeoff climbed where the vehicle stood
    assert [s.action for _, _, s in vehicle.log[:3]] == [NavAction.TAKEOFF] * 3
    assert vehicle.log[0][2].p_ned_m == pytest.approx((0.0, 0.0, -10.0))
    # the 2 s hold of item 1 counts from the first step inside its 1 m radius
    wp1 = run.point(1)
    t_in = next(t for t, p, s in vehicle.log if s.seq == 1 and hdist(p, wp1) <= 1.0 and abs(p[2] - wp1[2]) <= 0.5)
    t_done, _ = vehicle.when_reached(1)
    assert t_done - t_in == pytest.approx(2.0)
    # item 2 counts as reached on entering its 3 m radius, not at its centre
    _, p2 = vehicle.when_reached(2)
    assert 2.5 < hdist(p2, run.point(2)) <= 3.0


def test_a_finished_mission_stays_complete_and_reports_no_more_items():
    run = runner([item(0, WP, 5, 0, 10.0)])
    assert run.update(0.0, run.point(0), False).reached == (0,)
    again = run.update(1.0, (0.0, 0.0, -10.0), False)
    assert again.finished and again.reached == () and again.seq == 0
    assert again.action is NavAction.HOLD and again.p_ned_m == run.point(0)


def test_acceptance_is_horizontal_radius_and_vertical_band():
    # GIVEN a waypoint with a 3 m acceptance radius, 1 m vertical acceptance
    run = runner([item(0, WP, 10, 0, 10.0, p2=3.0), item(1, WP, 30, 0, 10.0)], r_alt=1.0)
    tgt = run.point(0)
    # WHEN 3.5 m away, or on top but 2 m too high, THEN not reached; at 2.9 m and 0.5 m high it is
    assert run.update(0.0, (tgt[0] - 3.5, tgt[1], tgt[2]), False).reached == ()
    assert run.update(0.1, (tgt[0], tgt[1], tgt[2] - 2.0), False).reached == ()
    step = run.update(0.2, (tgt[0] - 2.9, tgt[1], tgt[2] - 0.5), False)
    assert step.reached == (0,) and step.seq == 1 and step.action is NavAction.GOTO


def test_zero_acceptance_radius_means_the_default():
    run = runner([item(0, WP, 10, 0, 10.0, p2=0.0), item(1, WP, 30, 0, 10.0)], r=2.0)
    tgt = run.point(0)
    assert run.update(0.0, (tgt[0] - 2.5, tgt[1], tgt[2]), False).reached == ()
    assert run.update(0.1, (tgt[0] - 1.9, tgt[1], tgt[2]), False).reached == (0,)


def test_hold_time_runs_from_the_first_moment_inside_even_if_the_vehicle_drifts_out():
    run = runner([item(0, WP, 10, 0, 10.0, p1=2.0), item(1, WP, 30, 0, 10.0)])
    tgt = run.point(0)
    away = (tgt[0] - 5.0, tgt[1], tgt[2])
    assert run.update(10.0, tgt, False).reached == ()
    assert run.update(11.0, away, False).reached == ()  # PX4's time_inside does not restart
    assert run.update(11.99, tgt, False).reached == ()
    step = run.update(12.0, tgt, False)
    assert step.reached == (0,) and step.seq == 1


def test_loiter_time_holds_at_its_point_for_param1_seconds():
    run = runner([item(0, LOITER, 10, 0, 10.0, p1=5.0), item(1, WP, 30, 0, 10.0)])
    tgt = run.point(0)
    first = run.update(0.0, (0.0, 0.0, -10.0), False)
    assert first.action is NavAction.GOTO and first.p_ned_m == tgt and first.yaw_rad is None
    assert run.update(1.0, tgt, False).reached == ()
    assert run.update(5.9, tgt, False).reached == ()
    step = run.update(6.0, tgt, False)
    assert step.reached == (0,) and step.seq == 1


def test_relative_altitude_frames_add_the_home_altitude_and_absolute_ones_do_not():
    # GIVEN home 2 m above the local origin: 10 m relative = 500 m AMSL = NED z -12
    home_alt = HOME.alt_m + 2.0
    items = [item(0, WP, 10, 5, 10.0, frame=REL_INT), item(1, WP, 10, 5, 500.0, frame=ABS_INT),
             item(2, WP, 10, 5, 10.0, frame=REL), item(3, WP, 10, 5, 500.0, frame=ABS),
             item(4, TAKEOFF, here=True, z=10.0, frame=REL_INT), item(5, TAKEOFF, here=True, z=500.0, frame=ABS_INT)]
    run = runner(items, home_alt=home_alt)
    goals = []
    for seq in range(len(items)):
        assert run.set_current(seq)
        goals.append(run.update(0.0, (100.0, 100.0, -50.0), False).p_ned_m)
    for g in goals[:4]:
        assert g == pytest.approx((10.0, 5.0, -12.0), abs=0.02)
    assert goals[4] == pytest.approx((100.0, 100.0, -12.0)) and goals[5] == pytest.approx((100.0, 100.0, -12.0))


def test_takeoff_climbs_at_the_current_position_and_is_reached_at_altitude_in_the_air():
    run = runner([item(0, TAKEOFF, here=True, z=10.0), item(1, WP, 30, 0, 10.0)], r_alt=0.5)
    step = run.update(0.0, (3.0, 4.0, 0.0), True)
    assert step.action is NavAction.TAKEOFF and step.p_ned_m == (3.0, 4.0, -10.0)
    assert run.update(1.0, (3.0, 4.0, -10.0), True).reached == ()  # still "landed": not reached
    assert run.update(2.0, (3.2, 4.0, -9.6), False).reached == (0,)


def test_takeoff_with_a_position_climbs_towards_it():
    run = runner([item(0, TAKEOFF, 8, -3, 10.0, p4=90.0)])
    step = run.update(0.0, (0.0, 0.0, 0.0), True)
    assert step.action is NavAction.TAKEOFF
    assert step.p_ned_m == pytest.approx((8.0, -3.0, -10.0), abs=0.02)
    assert step.yaw_rad == pytest.approx(math.pi / 2)


def test_land_at_a_point_flies_there_at_altitude_then_descends_and_is_reached_on_touchdown():
    run = runner([item(0, LAND, 20, 0, 0.0)])
    far = run.update(0.0, (0.0, 0.0, -10.0), False)
    assert far.action is NavAction.GOTO and far.p_ned_m == pytest.approx((20.0, 0.0, -10.0), abs=0.02)
    over = run.update(5.0, (19.5, 0.0, -10.0), False)
    assert over.action is NavAction.LAND and over.p_ned_m == pytest.approx((20.0, 0.0, 0.0), abs=0.02)
    assert run.update(6.0, (25.0, 0.0, -5.0), False).action is NavAction.LAND  # no flip back to GOTO
    done = run.update(9.0, (20.0, 0.0, 0.0), True)
    assert done.reached == (0,) and done.finished and done.action is NavAction.IDLE


def test_land_here_lands_where_the_item_became_current():
    run = runner([item(0, LAND, here=True, z=0.0)])
    step = run.update(0.0, (7.0, -2.0, -10.0), False)
    assert step.action is NavAction.LAND and step.p_ned_m == pytest.approx((7.0, -2.0, 0.0))


def test_return_to_launch_hands_over_to_the_controller_and_is_reached_when_landed():
    run = runner([item(0, WP, 10, 0, 10.0), MissionItem(1, MIS, RTL, 0, 1, NAN, NAN, NAN, NAN, 0, 0, 0.0)])
    run.update(0.0, run.point(0), False)
    step = run.update(0.1, (10.0, 0.0, -10.0), False)
    assert step.seq == 1 and step.action is NavAction.RTL and step.p_ned_m is None
    assert run.update(30.0, (0.0, 0.0, 0.0), True).reached == (1,)


def test_change_speed_is_reached_at_once_and_sets_the_speed_of_the_next_legs():
    items = [item(0, WP, 10, 0, 10.0), MissionItem(1, MIS, SPEED, 0, 1, 1.0, 3.0, -1.0, 0.0, 0, 0, NAN),
             item(2, WP, 30, 0, 10.0), MissionItem(3, MIS, SPEED, 0, 1, 1.0, -2.0, -1.0, 0.0, 0, 0, NAN),
             item(4, WP, 50, 0, 10.0)]
    run = runner(items)
    assert run.update(0.0, (0.0, 0.0, -10.0), False).speed_m_s is None
    step = run.update(1.0, run.point(0), False)
    assert step.reached == (0, 1) and step.seq == 2 and step.speed_m_s == 3.0
    step = run.update(2.0, run.point(2), False)
    assert step.reached == (2, 3) and step.seq == 4 and step.speed_m_s is None


LAND_START = MissionCommand.DO_LAND_START


@pytest.mark.parametrize(("it", "result"), [
    (MissionItem(1, MIS, LAND_START, 0, 1, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0), None),  # what QGC sends
    (item(1, LAND_START, 30, 0, 0.0, frame=REL_INT), None),  # with the landing's position
    (MissionItem(1, MIS, LAND_START, 0, 1, 1.0, 0.0, 0.0, 0.0, 0, 0, 0.0), MissionResult.INVALID_PARAM1),
    (MissionItem(1, MIS, LAND_START, 0, 1, 0.0, 0.0, 0.0, 0.0, 910_000_000, 0, 0.0), MissionResult.INVALID_PARAM5_X),
    (MissionItem(1, Frame.LOCAL_NED, LAND_START, 0, 1, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0), MissionResult.UNSUPPORTED_FRAME),
])
def test_a_do_land_start_marker_is_accepted_with_reserved_params_only(it, result):
    assert validate_item(it) == result


def test_a_do_land_start_marker_is_reached_at_once_and_flies_nowhere():
    marker = item(2, LAND_START, 90, 90, 0.0)  # its position is a fixed wing's choice, never a goal
    items = [item(0, WP, 10, 0, 10.0), item(1, WP, 20, 0, 10.0), marker, item(3, WP, 30, 0, 10.0)]
    assert land_start_seq(items) == 2 and land_start_seq(items[:2]) is None
    run = runner(items)
    assert run.point(2) is None
    assert run.set_current(2)
    step = run.update(0.0, (20.0, 0.0, -10.0), False)
    assert step.reached == (2,) and step.seq == 3 and step.action is NavAction.GOTO
    assert step.p_ned_m == run.point(3)


def test_set_current_jumps_and_out_of_range_changes_nothing():
    items = [item(i, WP, 10.0 * (i + 1), 0, 10.0) for i in range(4)]
    run = runner(items)
    assert run.update(0.0, (0.0, 0.0, -10.0), False).seq == 0
    assert run.set_current(2)
    step = run.update(0.1, (0.0, 0.0, -10.0), False)
    assert step.seq == 2 and step.p_ned_m == run.point(2)
    assert not run.set_current(4) and not run.set_current(-1)
    assert run.current_seq == 2
    assert run.update(0.2, run.point(2), False).reached == (2,)
    # a finished mission restarts from where set_current points
    assert run.update(0.3, run.point(3), False).finished
    assert run.set_current(0) and not run.finished
    assert run.update(0.4, (0.0, 0.0, -10.0), False).seq == 0


def test_an_item_without_autocontinue_waits_there_until_set_current():
    run = runner([item(0, WP, 10, 0, 10.0, autocontinue=0), item(1, WP, 30, 0, 10.0)])
    tgt = run.point(0)
    step = run.update(0.0, tgt, False)
    assert step.reached == (0,) and step.seq == 0 and run.waiting
    held = run.update(10.0, tgt, False)
    assert held.reached == () and held.action is NavAction.HOLD and held.p_ned_m == tgt
    assert held.state is MissionState.ACTIVE
    assert run.set_current(1)
    assert run.update(11.0, tgt, False).seq == 1


def test_an_empty_mission_has_nothing_to_fly():
    step = runner([]).update(0.0, (0.0, 0.0, 0.0), True)
    assert step.state is MissionState.NO_MISSION and step.action is NavAction.IDLE and not step.finished


def test_the_runner_refuses_an_invalid_or_misnumbered_mission():
    with pytest.raises(ValueError, match="INVALID_PARAM7"):
        runner([item(0, WP, 10, 0, NAN)])
    with pytest.raises(ValueError, match="seq"):
        runner([item(1, WP, 10, 0, 10.0)])


def test_the_same_flight_twice_gives_the_same_steps():
    def flight():
        items = [item(0, TAKEOFF, here=True, z=10.0), item(1, WP, 15, 5, 12.0, p1=1.5, p2=1.0),
                 item(2, LOITER, 0, 10, 10.0, p1=2.0), item(3, LAND, here=True, z=0.0)]
        vehicle = Kinematic()
        vehicle.fly(runner(items))
        return vehicle.log

    assert flight() == flight()
