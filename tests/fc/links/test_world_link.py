"""World stream over real Zenoh sessions on loopback (explicit endpoints, scouting off): delivery, drops, liveliness.

The fc side's clock is driven explicitly through `now_s`; the only wall-clock use is the bounded wait for
delivery (`until`), which polls `drain` in a loop on time.monotonic() without sleeping.
"""

import argparse
import json
import time

import pytest
import zenoh

from fc.contracts.types import Obstacle, WorldSnapshot
from fc.contracts.world_codec import (
    MAX_PAYLOAD_BYTES,
    OBSTACLES_BUDGET_BYTES_PER_S,
    WorldBuffer,
    encode_obstacles,
    encode_target,
    obstacles_key,
    target_key,
)
from fc.contracts.zenoh_config import DEFAULT_ENDPOINT, add_zenoh_arguments, default_endpoint, session_settings
from fc.links.world_link import WorldLink, config_from_args, zenoh_config
from gcs.links.world_publisher import WorldPublisher
from sim.app.harness import free_port

TIMEOUT_S = 5.0
NOW = 1000.0  # the fc's clock in these tests: fixed, so nothing goes stale while we wait

def cfg(conf, key):
    return json.loads(conf.get_json(key))


def until(cond, *, each=None, timeout_s=TIMEOUT_S, why=None):
    """Call `each()` (publish, drain...) until `cond()` holds; fail after timeout_s of wall time (saying `why()`)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if each is not None:
            each()
        if cond():
            return
    raise AssertionError(f"not delivered within {timeout_s} s" + (f": {why()}" if why is not None else ""))


def wait_connected(pub, link, now_s=NOW):
    """Wait until the gcs knows the fc's subscriptions (a sample put before would be routed nowhere) and the fc has
    seen the gcs's liveliness token (its PUT resets the sequence check): for tests that publish a sample once."""
    until(lambda: pub.matched() and link.gcs_alive, each=lambda: link.drain(now_s))


def world(k, target=(10.0, 0.0, -5.0)):
    """A snapshot of the mission at step k (t = k / 50)."""
    return WorldSnapshot(k / 50.0, Obstacle("target", target, (1.0, 0.0, 0.0)),
                         (Obstacle("pillar", (20.0, 1.5, -5.0), (0.0, 0.0, 0.0), 1.5),
                          Obstacle("walker", (5.0, -2.0, -1.0), (0.0, 0.5, 0.0), 0.5)))


@pytest.fixture
def endpoint():
    return f"tcp/127.0.0.1:{free_port()}"


@pytest.fixture
def fc_session(endpoint):
    with zenoh.open(zenoh_config(listen=[endpoint])) as s:  # the fc listens, the gcs connects
        yield s


def gcs_session(endpoint):
    return zenoh.open(zenoh_config(connect=[endpoint]))


class Stream:
    """A publisher plus a link, and a step counter so every publish is a new mission step."""

    def __init__(self, pub, link):
        self.pub, self.link, self.k = pub, link, 0

    def publish_and_drain(self, target=(10.0, 0.0, -5.0)):
        self.pub.publish(world(self.k, target))
        self.k += 1
        self.link.drain(NOW)


# ---------------------------------------------------------------------------------------------- config


def test_config_is_peer_with_scouting_off_and_only_the_given_endpoints():
    c = zenoh_config(connect=["tcp/127.0.0.1:7447"])
    assert cfg(c, "mode") == "peer"
    assert cfg(c, "scouting/multicast/enabled") is False
    assert cfg(c, "scouting/gossip/enabled") is False
    assert cfg(c, "connect/endpoints") == ["tcp/127.0.0.1:7447"]
    assert cfg(c, "listen/endpoints") == []  # not zenoh's default tcp/[::]:0 on every interface
    assert cfg(c, "transport/link/rx/max_message_size") == 131072
    assert cfg(c, "transport/link/tx/lease") == 2000
    r = zenoh_config("router", listen=["tcp/127.0.0.1:7447", "tcp/127.0.0.1:7448"])
    assert cfg(r, "mode") == "router" and len(cfg(r, "listen/endpoints")) == 2
    with pytest.raises(ValueError):
        zenoh_config("server")


def test_config_file_is_the_base_and_flags_override_it(tmp_path, caplog):
    f = tmp_path / "z.json5"
    f.write_text('{ mode: "client", connect: { endpoints: ["tcp/127.0.0.1:9"] }, // json5 comment\n'
                 '  scouting: { multicast: { enabled: false } } }')
    c = zenoh_config(None, config_file=f)
    assert cfg(c, "mode") == "client" and cfg(c, "connect/endpoints") == ["tcp/127.0.0.1:9"]
    c = zenoh_config("peer", connect=["tcp/127.0.0.1:10"], config_file=f)
    assert cfg(c, "mode") == "peer" and cfg(c, "connect/endpoints") == ["tcp/127.0.0.1:10"]
    f.write_text("{ mode: 'peer' }")
    zenoh_config(None, config_file=f)
    assert "multicast scouting" in caplog.text


def test_settings_are_pure_data_and_one_function_builds_the_config_every_process_uses(tmp_path, caplog):
    import gcs.__main__
    import sim.__main__
    from fc.contracts import zenoh_config as zc

    s = session_settings("client", connect=["tcp/127.0.0.1:7447"])
    assert s.config_file is None and ("mode", '"client"') in s.inserts and ("connect/timeout_ms", "30000") in s.inserts
    c = zc.session_config(zenoh, s)
    assert cfg(c, "mode") == "client" and cfg(c, "connect/endpoints") == ["tcp/127.0.0.1:7447"]
    assert cfg(c, "scouting/multicast/enabled") is False and cfg(c, "connect/timeout_ms") == 30000
    assert cfg(c, "transport/link/rx/max_message_size") == zc.RX_MAX_MESSAGE_BYTES
    f = tmp_path / "z.json5"
    f.write_text("{ mode: 'peer' }")  # multicast left on: warned
    c = zc.session_config(zenoh, session_settings(None, connect=["tcp/127.0.0.1:9"], config_file=f))
    assert cfg(c, "mode") == "peer" and cfg(c, "connect/endpoints") == ["tcp/127.0.0.1:9"]
    assert "multicast scouting" in caplog.text
    # the shells use that one function with their own zenoh
    assert gcs.__main__.session_config is zc.session_config and sim.__main__.session_config is zc.session_config


def test_command_line_flags():
    p = argparse.ArgumentParser()
    add_zenoh_arguments(p)
    a = p.parse_args([])
    c = config_from_args(a, default_listen=[DEFAULT_ENDPOINT])
    assert cfg(c, "mode") == "peer" and cfg(c, "listen/endpoints") == [DEFAULT_ENDPOINT]
    assert cfg(c, "connect/endpoints") == []
    a = p.parse_args(["--zenoh-mode", "client", "--zenoh-connect", "tcp/10.0.0.2:7447",
                      "--zenoh-connect", "tcp/10.0.0.3:7447"])
    c = config_from_args(a, default_listen=[DEFAULT_ENDPOINT])
    assert cfg(c, "mode") == "client"
    assert cfg(c, "connect/endpoints") == ["tcp/10.0.0.2:7447", "tcp/10.0.0.3:7447"]
    assert cfg(c, "listen/endpoints") == []  # an explicit endpoint replaces the defaults
    with pytest.raises(SystemExit):
        p.parse_args(["--zenoh-mode", "server"])


def test_fc_connects_to_its_own_instance_endpoint_by_default():
    from fc.__main__ import build_parser, world_config

    for i in (0, 1, 9):
        c = world_config(build_parser().parse_args(["-i", str(i), "--world"]))
        assert cfg(c, "connect/endpoints") == [f"tcp/127.0.0.1:{7447 + i}"] == [default_endpoint(i)]
        assert cfg(c, "listen/endpoints") == [] and cfg(c, "mode") == "peer"
    c = world_config(build_parser().parse_args(["-i", "1", "--world", "--zenoh-listen", "tcp/127.0.0.1:9000"]))
    assert cfg(c, "connect/endpoints") == [] and cfg(c, "listen/endpoints") == ["tcp/127.0.0.1:9000"]


# ---------------------------------------------------------------------------------------------- delivery


def test_target_and_obstacles_arrive_and_snapshot_returns_them(fc_session, endpoint):
    link = WorldLink(fc_session, vehicle=1)
    assert link.snapshot(NOW) is None and not link.gcs_alive
    with gcs_session(endpoint) as gs, WorldPublisher(gs, vehicle=1) as pub:
        st = Stream(pub, link)
        until(lambda: link.snapshot(NOW) is not None and link.snapshot(NOW).obstacles, each=st.publish_and_drain)
        snap = link.snapshot(NOW)
        k = round(snap.t_s * 50)
        assert snap == world(k)
        assert link.gcs_alive
        c = link.counters()
        assert c["target_accepted"] >= 1 and c["obstacles_accepted"] >= 1
        assert all(c[d] == 0 for d in ("oversize", "not_json", "non_finite", "wrong_type", "stale",
                                        "non_increasing_seq"))
        assert link.snapshot(NOW + 1.0) is not None  # still fresh 1 s after the last receive
    assert link.snapshot(NOW + 1.01) is None  # then stale: the fc holds its own timer
    link.close()
    link.close()  # idempotent


def test_malformed_payloads_are_dropped_and_counted_while_good_ones_flow(fc_session, endpoint):
    link = WorldLink(fc_session, vehicle=1)
    with gcs_session(endpoint) as gs, WorldPublisher(gs, vehicle=1) as pub:
        st = Stream(pub, link)
        until(lambda: link.counters()["target_accepted"] >= 1, each=st.publish_and_drain)
        good = link.snapshot(NOW).target
        bad = [
            (target_key(1), b"{not json", "not_json"),
            (target_key(1), b'{"seq":999999,"t":1e400,"id":"target","p_ned_m":[0,0,0],"v_ned_m_s":[0,0,0]}',
             "non_finite"),
            (target_key(1), b'{"seq":999999,"t":0,"id":"target","p_ned_m":[0,0],"v_ned_m_s":[0,0,0]}',
             "wrong_type"),
            (target_key(1), b" " * 100_000, "oversize"),  # under the 128 KiB transport cap, over 64 KiB
            (target_key(1), encode_target(0, 0.0, Obstacle("target", (0.0, 0.0, 0.0))), "non_increasing_seq"),
            (obstacles_key(1), b'{"seq":999999,"t":0,"obstacles":[{"id":"x"}]}', "wrong_type"),
            (obstacles_key(1), b"\xff\xfe\x00", "not_json"),
        ]
        for key, payload, drop in bad:
            # put again until counted: the publisher's samples are express and may still be in flight, and
            # with a ring of one a good sample landing after a bad one replaces it before the drain sees it
            before = link.counters()[drop]
            until(lambda d=drop, n=before: link.counters()[d] >= n + 1,
                  each=lambda k=key, p=payload: (gs.put(k, p), link.drain(NOW)))
            assert link.snapshot(NOW).target == good  # the last good world is kept
        accepted = link.counters()["target_accepted"]
        until(lambda: link.counters()["target_accepted"] >= accepted + 3,
              each=lambda: st.publish_and_drain(target=(1.0, 2.0, 3.0)))
        assert link.snapshot(NOW).target.p_ned_m == (1.0, 2.0, 3.0)
    link.close()


# ---------------------------------------------------------------------------------------------- liveliness


def test_liveliness_put_then_delete_when_the_publisher_session_closes(fc_session, endpoint):
    link = WorldLink(fc_session, vehicle=1)
    gs = gcs_session(endpoint)
    pub = WorldPublisher(gs, vehicle=1)
    until(lambda: link.gcs_alive, each=lambda: link.drain(NOW))
    assert link.counters()["rx_alive_put"] == 1
    gs.close()  # without pub.close(): the session going away takes the token with it
    until(lambda: not link.gcs_alive, each=lambda: link.drain(NOW))
    assert link.counters()["rx_alive_delete"] == 1
    pub.close()  # after the session: harmless
    link.close()


def test_gcs_gone_drops_the_target_at_once_and_keeps_the_obstacles(fc_session, endpoint):
    link = WorldLink(fc_session, vehicle=1)
    gs = gcs_session(endpoint)
    pub = WorldPublisher(gs, vehicle=1)
    st = Stream(pub, link)
    until(lambda: link.gcs_alive and link.snapshot(NOW) is not None and link.snapshot(NOW).target is not None
          and link.snapshot(NOW).obstacles, each=st.publish_and_drain)
    obstacles = link.snapshot(NOW).obstacles
    gs.close()  # the gcs dies (its session takes the token with it)
    until(lambda: not link.gcs_alive, each=lambda: link.drain(NOW))
    snap = link.snapshot(NOW)  # the same fc time: not stale, but the target's publisher is gone
    assert snap is not None and snap.target is None and snap.obstacles == obstacles
    c = link.counters()
    assert c["target_cleared"] == 1 and c["target_held"] == 0 and c["obstacles_held"] == 1 and c["stale"] == 0
    assert link.snapshot(NOW + 1.01) is None  # the obstacles go when stale, as before
    pub.close()
    with gcs_session(endpoint) as gs2, WorldPublisher(gs2, vehicle=1) as pub2:  # a new gcs: the target is back
        st2 = Stream(pub2, link)
        until(lambda: link.snapshot(NOW + 2.0) is not None and link.snapshot(NOW + 2.0).target is not None,
              each=lambda: (pub2.publish(world(st2.k)), setattr(st2, "k", st2.k + 1), link.drain(NOW + 2.0)))
        assert link.gcs_alive
    link.close()


def test_lockstep_pacing_waits_for_a_late_stream_and_gives_up_on_a_silent_one(fc_session, endpoint):
    link = WorldLink(fc_session, vehicle=1)
    gs = gcs_session(endpoint)
    pub = WorldPublisher(gs, 1, zenoh.CongestionControl.BLOCK)  # each sample counted
    wait_connected(pub, link, 0.0)
    pub.publish(world(0))  # one sample at a time, so none is still in flight when the next test step runs
    until(lambda: link.counters()["rx_target"] == 1, each=lambda: link.drain(0.0))
    link.pace(0.05, lag_s=0.06)  # within the lag: no wait
    assert link.pacing["waits"] == 0
    pub.publish(world(1))  # in flight: pace at a later fc time holds until it has arrived
    link.pace(0.1, lag_s=0.06, timeout_wall_s=TIMEOUT_S)
    assert link.pacing == {"waits": 1, "wait_us": link.pacing["wait_us"], "gave_up": 0}
    assert link.snapshot(0.1).target is not None
    link.pace(0.5, lag_s=0.06, timeout_wall_s=0.01)  # a silent publisher: one bounded wait, then no more
    assert link.pacing["waits"] == 2 and link.pacing["gave_up"] == 1
    link.pace(0.55, lag_s=0.06, timeout_wall_s=TIMEOUT_S)
    assert link.pacing["waits"] == 2
    snap = link.snapshot(1.2)  # and the target goes stale as usual (1 s after it arrived at fc time 0.1)
    assert snap is None or snap.target is None
    pub.publish(world(2))  # the stream is back: pacing is armed again on its first sample
    until(lambda: link.snapshot(2.0) is not None, each=lambda: link.drain(2.0))
    link.pace(2.01, lag_s=0.0)  # 0 disables it
    assert link.pacing["waits"] == 2 and link.counters()["pace_gave_up"] == 1
    gs.close()
    link.close()


def test_lockstep_pacing_leaves_a_slow_publisher_alone_between_its_samples(fc_session, endpoint):
    link = WorldLink(fc_session, vehicle=1)
    gs = gcs_session(endpoint)
    pub = WorldPublisher(gs, 1, zenoh.CongestionControl.BLOCK)  # each sample counted
    wait_connected(pub, link, 0.0)
    for k, t in enumerate((0.0, 0.1, 0.2)):  # a 10 Hz publisher
        pub.publish(world(k))
        until(lambda t=t, k=k: link.snapshot(t) is not None and link.snapshot(t).target is not None
              and link.counters()["rx_target"] == k + 1, each=lambda t=t: link.drain(t))
    link.pace(0.45, lag_s=0.06, timeout_wall_s=TIMEOUT_S)  # 0.25 s < 3 intervals of 0.1 s: no wait
    assert link.pacing["waits"] == 0
    link.pace(0.55, lag_s=0.06, timeout_wall_s=0.01)  # 0.35 s: three of its intervals late, waited for
    assert link.pacing["waits"] == 1
    gs.close()
    link.close()


def test_liveliness_history_and_a_restarted_publisher(fc_session, endpoint):
    gs = gcs_session(endpoint)
    pub = WorldPublisher(gs, vehicle=1)
    for k in range(200):  # a long-running gcs: its seq is far ahead
        pub.publish(world(k))
    # the fc's link comes up after the token exists: history=True reports it
    link = WorldLink(fc_session, vehicle=1)
    st = Stream(pub, link)
    st.k = 200
    until(lambda: link.gcs_alive and link.counters()["target_accepted"] >= 1, each=st.publish_and_drain)
    pub.close()
    until(lambda: not link.gcs_alive, each=lambda: link.drain(NOW))
    gs.close()
    # a new gcs process: seq starts at 0 again, accepted because the token re-appeared
    with gcs_session(endpoint) as gs2, WorldPublisher(gs2, vehicle=1) as pub2:
        assert pub2.seq == 0
        # its mission clock stays at t = 0, behind the old publisher's t >= 4 s as its seq is behind 200:
        # whenever the token PUT lands (or the restart rule fires), a (7, 7, 7) served can only be its sample
        def publish_t0_and_drain():
            pub2.publish(world(0, target=(7.0, 7.0, 7.0)))
            link.drain(NOW)

        def served_from_restart():
            snap = link.snapshot(NOW)  # None while the old target is cleared and no new one is decoded yet
            target = snap.target if snap is not None else None
            return target is not None and target.p_ned_m == (7.0, 7.0, 7.0)
        until(served_from_restart, each=publish_t0_and_drain)
        until(lambda: link.gcs_alive and link.counters()["rx_alive_put"] == 2, each=publish_t0_and_drain)
    link.close()


# ---------------------------------------------------------------------------------------------- vehicles


def open_topology(topology):
    """Sessions (infra, fc1, fc2, gcs1, gcs2) for two vehicles sharing one Zenoh network.

    router: a router and four clients connected to it (peers behind a router do not hear each other
    when gossip is off: zenoh's failover brokering needs gossip). peers: each fc listens, each gcs
    connects to both fcs.
    """
    if topology == "router":
        ep = f"tcp/127.0.0.1:{free_port()}"
        infra = [zenoh.open(zenoh_config("router", listen=[ep]))]
        return infra, [zenoh.open(zenoh_config("client", connect=[ep])) for _ in range(4)]
    eps = [f"tcp/127.0.0.1:{free_port()}" for _ in range(2)]
    fcs = [zenoh.open(zenoh_config(listen=[ep])) for ep in eps]
    return [], [*fcs, *(zenoh.open(zenoh_config(connect=eps)) for _ in range(2))]


@pytest.mark.parametrize("topology", ["router", "peers"])
def test_two_vehicles_on_one_network_do_not_cross_talk(topology):
    infra, (fc1, fc2, g1, g2) = open_topology(topology)
    try:
        link1 = WorldLink(fc1, vehicle=1, buffer=WorldBuffer())
        link2 = WorldLink(fc2, vehicle=2, buffer=WorldBuffer())
        pub1, pub2 = WorldPublisher(g1, vehicle=1), WorldPublisher(g2, vehicle=2)
        s1, s2 = Stream(pub1, link1), Stream(pub2, link2)

        def both():
            s1.publish_and_drain(target=(1.0, 1.0, -1.0))
            s2.publish_and_drain(target=(2.0, 2.0, -2.0))

        until(lambda: link1.counters()["target_accepted"] >= 5 and link2.counters()["target_accepted"] >= 5,
              each=both)
        assert link1.snapshot(NOW).target.p_ned_m == (1.0, 1.0, -1.0)
        assert link2.snapshot(NOW).target.p_ned_m == (2.0, 2.0, -2.0)
        assert link1.gcs_alive and link2.gcs_alive
        for link, s in ((link1, s1), (link2, s2)):  # every sample a link saw was its own vehicle's
            c = link.counters()
            assert c["rx_target"] <= s.k and c["rx_obstacles"] <= s.k and c["rx_alive_put"] == 1
            assert sum(c[d] for d in ("not_json", "wrong_type", "non_increasing_seq", "stale")) == 0
        g2.close()  # vehicle 2's gcs goes away: only link2 sees it
        until(lambda: not link2.gcs_alive, each=lambda: (link1.drain(NOW), link2.drain(NOW)))
        assert link1.gcs_alive and link1.counters()["rx_alive_delete"] == 0
        for x in (pub1, pub2, link1, link2):
            x.close()
    finally:
        for sess in (g2, g1, fc2, fc1, *infra):
            sess.close()


def test_payload_json_is_the_interfaces_md_schema(fc_session, endpoint):
    """What a third-party subscriber sees on the keys (interfaces.md 5)."""
    got = {}
    subs = [fc_session.declare_subscriber(k, zenoh.handlers.RingChannel(1)) for k in (target_key(3), obstacles_key(3))]
    with gcs_session(endpoint) as gs, WorldPublisher(gs, vehicle=3) as pub:
        def pump():
            pub.publish(world(pub.seq))
            for key, sub in zip(("target", "obstacles"), subs):
                s = sub.try_recv()
                if s is not None:
                    got[key] = json.loads(s.payload.to_bytes())

        until(lambda: len(got) == 2, each=pump)
    assert set(got["target"]) == {"seq", "t", "id", "p_ned_m", "v_ned_m_s"} and got["target"]["id"] == "target"
    assert set(got["obstacles"]) == {"seq", "t", "obstacles"}
    assert [set(o) for o in got["obstacles"]["obstacles"]] == [{"id", "p_ned_m", "v_ned_m_s", "radius_m"}] * 2
    for s in subs:
        s.undeclare()


# ---------------------------------------------------------------------------------------------- decode budget


def big_set(k, n=550):
    """A valid set of n obstacles (about 48 KB encoded) at step k."""
    return encode_obstacles(k, k / 50.0, [Obstacle(f"o{i}", (i * 1.123456, -i * 0.5, -10.0), (0.1, 0.0, 0.0), 0.5)
                                          for i in range(n)])


def test_a_flood_of_large_sets_is_decoded_within_the_budget_latest_wins(fc_session, endpoint):
    """Every drain is a 2 ms control step of fc time; sets come faster than the budget lets them be decoded."""
    link = WorldLink(fc_session, vehicle=1)
    payloads = [big_set(k) for k in range(1, 401)]
    size = len(payloads[0])
    with gcs_session(endpoint) as gs:
        pub = gs.declare_publisher(obstacles_key(1), congestion_control=zenoh.CongestionControl.BLOCK)
        now = NOW
        k = 0

        def publish_two_and_drain():
            nonlocal now, k
            for _ in range(2):
                if k < len(payloads):
                    pub.put(payloads[k])
                    k += 1
            link.drain(now)
            now += 0.002

        until(lambda: k >= len(payloads) and link.counters()["superseded"] > 0, each=publish_two_and_drain,
              timeout_s=30.0)
        c = link.counters()
        fc_s = now - NOW
        budget_sets = 1 + (MAX_PAYLOAD_BYTES + fc_s * OBSTACLES_BUDGET_BYTES_PER_S) / size
        assert 1 <= c["obstacles_accepted"] <= budget_sets  # bounded by the budget, not by the arrivals
        assert c["superseded"] >= 1 and c["budget_waits_obstacles"] >= 1
        assert c["rx_obstacles"] == c["obstacles_accepted"] + c["superseded"] + int(link._obstacles.pending is not None)
        # latest wins: the set decoded last is the newest that was waiting when the budget allowed
        snap = link.snapshot(now)
        assert snap is not None and len(snap.obstacles) == 550
        pub.undeclare()
    link.close()


def test_a_mission_size_stream_is_never_held_back_by_the_budget(fc_session, endpoint):
    link = WorldLink(fc_session, vehicle=1)
    # every sample is counted: BLOCK (the default DROP loses one now and then when the machine is loaded)
    with gcs_session(endpoint) as gs, WorldPublisher(gs, 1, zenoh.CongestionControl.BLOCK) as pub:
        wait_connected(pub, link)  # each snapshot is published once
        now = NOW
        for k in range(1, 101):  # 2 s of a 50 Hz stream, drained every 2 ms of fc time
            pub.publish(world(k))

            def both_in(k=k):
                c = link.counters()
                return (c["obstacles_accepted"] >= k and c["target_accepted"] >= k) or c["superseded"] > 0

            until(both_in, each=lambda t=now: link.drain(t), why=lambda k=k: f"sample {k}: {link.counters()}")
            now += 0.02
        c = link.counters()
        assert c["obstacles_accepted"] == 100 and c["target_accepted"] == 100
        assert c["superseded"] == 0 and c["budget_waits_obstacles"] == 0 and c["budget_waits_target"] == 0
    link.close()
