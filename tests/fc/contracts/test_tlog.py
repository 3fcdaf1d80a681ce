"""fc.contracts.tlog: the fc's .tlog records stamped on the sim clock, read back by pymavlink."""

import pytest
from pymavlink import mavutil

from fc.contracts.mav import mav
from fc.contracts.tlog import SimClock, TlogWriter


def test_the_sim_clock_follows_sim_time_after_one_wall_anchor(tmp_path):
    sim_t = [None]
    clock = SimClock(lambda: sim_t[0])
    before = clock()  # no sim time yet: the wall clock
    sim_t[0] = 100.0
    anchor = clock()
    assert anchor >= before
    sim_t[0] = 160.0
    assert clock() == anchor + 60.0  # a minute of sim time, however little wall time passed
    sim_t[0] = 3.0  # a new sim, its clock from 0 again: the log stays in order
    assert clock() == anchor + 60.0
    sim_t[0] = 4.0
    assert clock() == anchor + 61.0
    w = TlogWriter(tmp_path / "s.tlog", clock)
    sender = mav.MAVLink(None, 1, 1)
    for t in (10.0, 12.5):
        sim_t[0] = t
        w.write(mav.MAVLink_heartbeat_message(2, 12, 0, 0, 4, 3).pack(sender))
    w.close()
    log = mavutil.mavlink_connection(str(tmp_path / "s.tlog"))
    stamps = [log.recv_match()._timestamp for _ in range(2)]
    assert stamps[1] - stamps[0] == pytest.approx(2.5, abs=1e-5)
