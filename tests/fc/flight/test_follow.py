"""fc.flight.follow: the target estimate, PX4's FLW_TGT_* follow point and orbit, the shadow that leads, crowding."""

import itertools
import math

import pytest

from fc.contracts.types import Obstacle
from fc.flight.follow import (
    CAPTURE,
    STANDOFF_CLEARANCE_M,
    FollowConfig,
    Follower,
    TargetTracker,
    offset_of,
    stand_off,
)

DT = 0.02  # 50 Hz samples (the world stream's rate)
A_MAX = 4.0


def fly_target(f, cfg, path, seconds, offset, vehicle=(0.0, 0.0, -10.0), home_d=0.0, v_known=True):
    """Sample `path(t) -> (p, v)` at 50 Hz for `seconds`; the goal of each sample."""
    goals = []
    for k in range(round(seconds / DT)):
        t = k * DT
        p, v = path(t)
        f.sample("world", t, p, v if v_known else None, cfg, A_MAX)
        goals.append((t, p, v, f.goal(offset, vehicle, home_d, A_MAX, DT)))
    return goals


def test_a_steadily_moving_target_is_estimated_without_lag():
    # Given a target at 1.5 m/s East, sampled at 50 Hz, with positions only (FOLLOW_TARGET without the VEL bit)
    tr = TargetTracker()
    for k in range(200):
        t = k * DT
        tr.update(t, (0.0, 1.5 * t, -5.0), None, 0.1, A_MAX)
    p, v, a = tr.estimate()
    # Then position and velocity are the target's, the acceleration zero
    assert math.dist(p, (0.0, 1.5 * 199 * DT, -5.0)) < 1e-6
    assert v == pytest.approx((0.0, 1.5, 0.0), abs=1e-6) and a == pytest.approx((0.0, 0.0, 0.0), abs=1e-6)


def test_the_acceleration_estimate_is_bounded_and_a_gap_restarts_it():
    tr = TargetTracker()
    tr.update(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, A_MAX)
    tr.update(DT, (0.0, 0.0, 0.0), (15.0, 0.0, 0.0), 0.0, A_MAX)  # a velocity step of 15 m/s in one sample
    assert math.hypot(*tr.estimate().a_ned_m_s2) <= A_MAX + 1e-9
    tr.update(DT + 2.0, (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, A_MAX, 1.0)  # 2 s later (> FT_LOSS_T): a new start
    assert tr.estimate().a_ned_m_s2 == (0.0, 0.0, 0.0) and tr.estimate().p_ned_m == (1.0, 0.0, 0.0)


def test_the_shadow_turns_a_corner_at_the_bounded_acceleration_and_meets_the_target_after_it():
    # Given a target at 1.45 m/s North that turns East at once at t = 2 s (a 90 deg corner)
    def path(t):
        if t < 2.0:
            return (1.45 * t, 0.0, -10.0), (1.45, 0.0, 0.0)
        return (2.9, 1.45 * (t - 2.0), -10.0), (0.0, 1.45, 0.0)

    goals = fly_target(Follower(), FollowConfig(), path, 6.0, CAPTURE)
    # Then the goal's acceleration never exceeds the reference generator's limit
    assert max(math.hypot(*g[3].a_ned_m_s2) for g in goals) <= A_MAX + 1e-9
    # and it turns (accelerates East, brakes North) right after the corner
    *_, g = next(x for x in goals if x[0] >= 2.2)
    assert g.a_ned_m_s2[1] > 1.0 and g.a_ned_m_s2[0] < -1.0
    # and 1.5 s after the corner it is on the target again (within 5 cm), 3 s after at its velocity too
    _, p, v, g = next(x for x in goals if x[0] >= 3.5)
    assert math.dist(g.p_ned_m, p) < 0.05
    _, p, v, g = next(x for x in goals if x[0] >= 5.0)
    assert math.dist(g.p_ned_m, p) < 0.05 and math.dist(g.v_ned_m_s, v) < 0.05


def test_a_circling_target_is_led_with_its_centripetal_acceleration():
    r, w = 5.0, 0.3  # 1.5 m/s

    def path(t):
        c, s = math.cos(w * t), math.sin(w * t)
        return (r * c, r * s, -10.0), (-r * w * s, r * w * c, 0.0)

    goals = fly_target(Follower(), FollowConfig(), path, 20.0, CAPTURE)
    t, p, v, g = goals[-1]
    # the goal sits on the target, moves with it and accelerates towards the centre at v^2 / r
    assert math.dist(g.p_ned_m, p) < 0.05 and math.dist(g.v_ned_m_s, v) < 0.05
    a_centre = (-r * w * w * math.cos(w * t), -r * w * w * math.sin(w * t), 0.0)
    assert math.dist(g.a_ned_m_s2, a_centre) < 0.1


@pytest.mark.parametrize("angle_deg,bearing_deg", [(180.0, 180.0), (90.0, 90.0), (-90.0, -90.0), (0.0, 0.0)])
def test_the_follow_point_is_at_the_follow_angle_from_the_target_course_clockwise(angle_deg, bearing_deg):
    # Given a target moving North at 2 m/s and the vehicle already at the bearing PX4 would put it
    cfg = FollowConfig(distance_m=8.0, angle_deg=angle_deg)
    start = (8.0 * math.cos(math.radians(bearing_deg)), 8.0 * math.sin(math.radians(bearing_deg)), -8.0)
    goals = fly_target(Follower(), cfg, lambda t: ((2.0 * t, 0.0, 0.0), (2.0, 0.0, 0.0)), 10.0, offset_of(cfg),
                       vehicle=start)
    _, p, _, g = goals[-1]
    # Then the goal is FLW_TGT_DST from the target, at FLW_TGT_FA from its course (0 front, 90 right = East)
    b = math.degrees(math.atan2(g.p_ned_m[1] - p[1], g.p_ned_m[0] - p[0]))
    assert math.hypot(g.p_ned_m[0] - p[0], g.p_ned_m[1] - p[1]) == pytest.approx(8.0, abs=0.05)
    assert abs((b - bearing_deg + 180.0) % 360.0 - 180.0) < 1.0
    # and FLW_TGT_HT above home (2D), moving with the target
    assert g.p_ned_m[2] == pytest.approx(-8.0) and g.v_ned_m_s[0] == pytest.approx(2.0, abs=0.05)


def test_the_orbit_turns_to_a_new_angle_no_faster_than_max_vel_over_distance():
    # Given a static target and the vehicle North of it; the follow angle puts the point South (course North)
    cfg = FollowConfig(distance_m=8.0, angle_deg=180.0, max_vel_m_s=2.0)
    f = Follower()
    f.sample("mavlink", 0.0, (0.0, 0.0, 0.0), None, cfg, A_MAX)
    f.goal(offset_of(cfg), (8.0, 0.0, -8.0), 0.0, A_MAX, DT)  # starts at the vehicle's bearing (North)
    f.sample("mavlink", DT, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), cfg, A_MAX)
    bearings = []
    for k in range(2, 700):  # the target starts moving North: the point must go round to the South
        f.sample("mavlink", k * DT, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), cfg, A_MAX)
        p = f.point(offset_of(cfg), (8.0, 0.0, -8.0), 0.0, DT, 0.0).p_ned_m
        bearings.append(math.atan2(p[1], p[0]))
    rate = max(abs((b1 - b0 + math.pi) % (2 * math.pi) - math.pi) for b0, b1 in itertools.pairwise(bearings)) / DT
    assert rate <= 1.02 * 2.0 / 8.0  # (seen from the true target: the estimate drifts by a few mm)
    assert abs(abs(bearings[-1]) - math.pi) < 0.05  # ... and gets there


def test_3d_altitude_mode_keeps_the_height_above_the_target():
    cfg = FollowConfig(height_m=10.0, alt_mode="3d")
    goals = fly_target(Follower(), cfg, lambda t: ((0.0, 0.0, -3.0), (0.0, 0.0, 0.0)), 1.0, offset_of(cfg),
                       vehicle=(8.0, 0.0, -10.0))
    assert goals[-1][3].p_ned_m[2] == pytest.approx(-13.0)


def test_a_crowded_point_stands_off_on_the_free_side_with_the_clearance():
    # Given spheres closing in on a point from North, East and South, leaving it too little clearance
    obs = (Obstacle("n", (1.6, 0.0, 0.0), radius_m=1.2), Obstacle("e", (0.0, 1.7, 0.0), radius_m=1.2),
           Obstacle("s", (-1.6, 0.0, 0.0), radius_m=1.2))
    p, crowded = stand_off((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), obs, 0.4)
    # Then the goal moves West (the free side) to the nearest point with the clearance, and is marked crowded
    assert crowded and p[1] < 0.0
    assert min(math.dist(p, o.p_ned_m) - o.radius_m - 0.4 for o in obs) >= STANDOFF_CLEARANCE_M - 1e-9
    assert math.dist(p, (0.0, 0.0, 0.0)) < 1.0
    # and a point far from every obstacle is left alone
    assert stand_off((10.0, 0.0, 0.0), (0.0, 0.0, 0.0), obs, 0.4) == ((10.0, 0.0, 0.0), False)
    # and obstacles passing by (not settled about the point) are the avoidance's alone
    passing = tuple(Obstacle(o.id, o.p_ned_m, (0.0, 1.0, 0.0), o.radius_m) for o in obs)
    assert stand_off((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), passing, 0.4) == ((0.0, 0.0, 0.0), False)
