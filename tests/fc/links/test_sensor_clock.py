"""fc.links.loop.SensorClock: a HIL_SENSOR off the sim's clock is refused; a restarted clock is taken."""

from fc.links.loop import SENSOR_JUMP_US, SENSOR_RESTART_RUN, SensorClock

PERIOD_US = 2000


def test_the_first_time_and_each_following_period_are_taken():
    c = SensorClock()
    assert all(c.accept(10_000 + k * PERIOD_US) for k in range(100))


def test_a_forged_time_is_refused_and_the_clock_goes_on():
    c = SensorClock()
    assert c.accept(5_000_000)
    for forged in (2**64 - 1, 0, 4_999_999, 5_000_000, 5_000_000 + SENSOR_JUMP_US + 1):
        assert not c.accept(forged)
    assert c.accept(5_000_000 + PERIOD_US)  # the sim's next frame: the clock never moved


def test_a_restarted_clock_is_taken_after_a_consistent_run():
    c = SensorClock()
    assert c.accept(60_000_000)
    results = [c.accept(PERIOD_US * (k + 1)) for k in range(SENSOR_RESTART_RUN)]
    assert results == [False] * (SENSOR_RESTART_RUN - 1) + [True]
    assert c.accept(PERIOD_US * (SENSOR_RESTART_RUN + 1))
    assert not c.accept(60_000_000 + PERIOD_US)  # the old clock is gone


def test_scattered_forgeries_never_make_a_run():
    c = SensorClock()
    t = 1_000_000
    assert c.accept(t)
    for k in range(10 * SENSOR_RESTART_RUN):
        assert not c.accept(2**63 + (k % 2) * 2**40)  # alternating far apart: never consistent
        t += PERIOD_US
        assert c.accept(t)


def test_reset_forgets_the_clock():
    c = SensorClock()
    assert c.accept(9_000_000)
    c.reset()
    assert c.accept(PERIOD_US)


def test_a_frame_not_flown_on_lets_one_more_frame_of_its_time_in():
    c = SensorClock()
    assert c.accept(1_000_000)
    assert c.accept(1_002_000)  # a forged bad frame with the sim's next time
    c.allow_repeat()  # the estimator dropped its sample
    assert c.accept(1_002_000)  # the sim's own frame of that time is taken
    assert not c.accept(1_002_000)  # once
    assert c.accept(1_004_000)
    assert not c.accept(1_004_000)  # a repeat without allow_repeat stays refused
    c.allow_repeat()
    assert not c.accept(1_002_000)  # only the time just taken, never an older one
