"""The reference generator's jerk limit: a reversed velocity command turns the reference acceleration gently."""

import math

from fc.control.refgen import J_MAX_M_S3, ReferenceGenerator

DT = 0.002


def test_a_reversed_command_is_jerk_limited():
    g = ReferenceGenerator()
    g.reset((0.0, 0.0, -10.0), (3.0, 0.0, 0.0))
    a_prev = g.a_d
    for _ in range(2000):  # a full reversal, 3 m/s -> -3 m/s, asks w_r^2 * 6 = 24 m/s^3 at first
        _, _, a = g.update((-3.0, 0.0, 0.0), g.x_d, DT)
        assert math.dist(a, a_prev) <= J_MAX_M_S3 * DT * (1 + 1e-12)
        a_prev = a
    assert abs(g.v_d[0] + 3.0) < 0.05  # and it still gets there


def test_small_commands_are_not_touched_by_the_limit():
    g = ReferenceGenerator()
    g.reset((0.0, 0.0, -10.0))
    w = g.cfg.w_r_rad_s
    for i in range(500):
        v = (0.5 * math.sin(i * DT), 0.2, -0.1)
        (vx, vy, vz), (ax, ay, az) = g.v_d, g.a_d
        # the second-order law of control.md 4.4, bit for bit
        want = (ax + (w * w * (v[0] - vx) - 2 * w * ax) * DT, ay + (w * w * (v[1] - vy) - 2 * w * ay) * DT,
                az + (w * w * (v[2] - vz) - 2 * w * az) * DT)
        assert g.update(v, g.x_d, DT)[2] == want
