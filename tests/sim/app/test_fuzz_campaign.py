"""The fuzz campaign's own robustness: a dead fc is counted and restarted, and the run goes on; its sizes."""

import signal

from sim.app.fuzz import corpus
from sim.app.fuzz.campaign import FULL, NAN_IS_DEFAULT, QUICK, Campaign, Link, PhaseKind, Source, sizes_for_frames


def test_the_full_size_is_ten_million_random_bytes_per_link_and_quick_is_smaller():
    assert FULL.random_bytes_per_link == 10**7
    assert all(getattr(QUICK, f) < getattr(FULL, f) for f in QUICK.__dataclass_fields__)
    small = sizes_for_frames(10)
    assert small.mutated_per_link == 10 and small.random_bytes_per_link < QUICK.random_bytes_per_link


def test_nan_is_only_excused_where_it_means_default_for_supported_commands():
    assert set(NAN_IS_DEFAULT) <= set(corpus.supported_commands())
    # a NaN in the slot a command reads is a fault the sweep keeps
    assert 1 not in NAN_IS_DEFAULT[corpus.mav.MAV_CMD_COMPONENT_ARM_DISARM]
    assert 2 not in NAN_IS_DEFAULT[corpus.mav.MAV_CMD_DO_SET_MODE]


def test_a_killed_fc_is_a_crash_it_is_restarted_and_the_next_phase_runs(tmp_path):
    c = Campaign(tmp_path, 0, sizes_for_frames(20))
    try:
        c.sim.start()
        c._start_fc()
        c.ensure_hover()

        def kill(res):
            c.stack.kill("fc", signal.SIGKILL)
            while True:  # the next look at the fc finds it gone (FcGone), which the phase handles
                c.tick(0.05)

        c.run_phase(PhaseKind.RANDOM, Link.GCS, Source.ATTACKER, kill)
        c.run_phase(PhaseKind.RANDOM, Link.GCS, Source.OWN, c.random_body(Link.GCS, Source.OWN))
        assert c.crashes == 1 and c.crash_reasons == ["exited"]
        assert c.phases[0].crashes == 1 and c.stack.fc_starts == 2
        assert c.phases[1].skipped is None and c.phases[1].frames > 0 and c.aborted is None
        assert c._hovering()
    finally:
        c.close()
