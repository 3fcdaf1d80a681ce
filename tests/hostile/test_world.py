"""Hostile world payloads (sim.app.fuzz.corpus.hostile_world) over a real Zenoh session on loopback, mid-hover.

The fc's WorldLink (explicit endpoints, scouting off) feeds the hovering target's control steps; a publisher
session puts a good target, then hostile payloads of every class, one at a time (each drained before the
next: the fc's rings hold one sample per key). Nothing may crash or change, the hover holds, the last good
target is kept, and every malformed payload is dropped and counted.
"""

import random
import time

import pytest
import zenoh

from fc.contracts.types import Obstacle
from fc.contracts.world_codec import Drop, encode_target, obstacles_key, target_key
from fc.contracts.zenoh_config import RX_MAX_MESSAGE_BYTES
from fc.links.world_link import WorldLink, zenoh_config
from sim.app.fuzz import corpus
from sim.app.fuzz.target import SYSID, BatchResult, HostileTarget, changes, survival_failures
from sim.app.harness import free_port

DELIVERY_S = 5.0  # wall clock: a put not delivered by then is a failure (loopback takes milliseconds)
SETTLE_STEPS = 500  # at most 1 s of fc time for the link to finish decoding what it received
RETRY_S = 0.05  # the first put is repeated this often until the sessions are connected
ROUNDS = 3  # every fault class this many times (seeded order)
VALID_BUT_HOSTILE = {corpus.WorldFault.REGRESSING_SEQ, corpus.WorldFault.HUGE_OBSTACLE,
                     corpus.WorldFault.MANY_OBSTACLES}
KEYS = {corpus.WorldKey.TARGET: target_key(SYSID), corpus.WorldKey.OBSTACLES: obstacles_key(SYSID)}
RX = {corpus.WorldKey.TARGET: "target", corpus.WorldKey.OBSTACLES: "obstacles"}
REPEATS = (Drop.NON_INCREASING_SEQ,)  # a good target put again while the sessions reconnect arrives twice


class World:
    """The fc's world link and a publisher session on one loopback endpoint."""

    def __init__(self):
        ep = f"tcp/127.0.0.1:{free_port()}"
        self.fc_session = zenoh.open(zenoh_config(listen=[ep]))
        self.link = WorldLink(self.fc_session, vehicle=SYSID)
        self.pub = zenoh.open(zenoh_config(connect=[ep]))
        self.now_s = 0.0

    def source(self, t_s):
        self.now_s = t_s
        self.link.drain(t_s)
        return self.link.snapshot(t_s)

    def put_hostile(self, key, payload):
        """A hostile payload: over the session's RX_MAX_MESSAGE_BYTES the fc's transport refuses it (and the
        link reconnects), so it is never delivered; else as `put`. Whether it reached the world link."""
        if len(payload) > RX_MAX_MESSAGE_BYTES:
            self.pub.put(KEYS[key], payload)
            return False
        self.put(key, payload)
        return True

    def put(self, key, payload, *, until_connected=False):
        """Put one payload and drain until the fc's link received it (bounded by wall time); `until_connected`:
        put it again every RETRY_S until it arrives (the sessions may still be connecting)."""
        rx = RX[key]
        n = self.link.received[rx]
        self.pub.put(KEYS[key], payload)
        deadline = time.monotonic() + DELIVERY_S
        again = time.monotonic() + RETRY_S
        while self.link.received[rx] == n:
            now = time.monotonic()
            assert now < deadline, f"a {rx} payload was not delivered within {DELIVERY_S} s"
            if until_connected and now > again:
                again = now + RETRY_S
                self.pub.put(KEYS[key], payload)
            self.link.drain(self.now_s)

    def close(self):
        self.link.close()
        self.pub.close()
        self.fc_session.close()


@pytest.fixture
def world_hover():
    w = World()
    t = HostileTarget(world=w.source)
    try:
        t.hover()
        yield t, w
    finally:
        t.close()
        w.close()


def dropped(w, but=()):
    """The payloads the fc's world link dropped, all classes but `but`."""
    c = w.link.counters()
    return sum(c[d.value] for d in Drop if d not in but)


def test_hostile_world_payloads_change_nothing(world_hover):
    t, w = world_hover
    hover = t.hover_ned_m
    seq, pub_t = 1, 0.0
    good = Obstacle("target", (round(hover[0] + 5.0, 2), round(hover[1], 2), round(hover[2], 2)), (0.0, 0.0, 0.0))
    w.put(corpus.WorldKey.TARGET, encode_target(seq, pub_t, good), until_connected=True)
    t.step(5)
    held = w.link.snapshot(w.now_s).target
    assert held == good
    before = t.fingerprint()
    t.excursion_m = 0.0
    rng = random.Random(12)
    faults = [f for _ in range(ROUNDS) for f in corpus.WorldFault]
    rng.shuffle(faults)
    malformed = 0
    for fault in faults:
        seq, pub_t = seq + 1, pub_t + 0.02
        case = corpus.world_payload(rng, fault, corpus.WorldNow(seq, pub_t, hover))
        delivered = w.put_hostile(case.key, case.payload)
        malformed += delivered and fault not in VALID_BUT_HOSTILE
        t.step(5)
        seq, pub_t = seq + 1, pub_t + 0.02
        w.put(corpus.WorldKey.TARGET, encode_target(seq, pub_t, good), until_connected=True)  # keep it fresh
        t.step(5)
    assert t.crashes == 0, t.crash_log
    assert changes(before, t.fingerprint()) == []
    assert w.link.snapshot(w.now_s).target == good
    assert dropped(w) >= malformed
    assert t.excursion_m < 0.3
    assert survival_failures(t, BatchResult()) == []


def test_malformed_world_payloads_are_dropped_and_the_good_target_kept(world_hover):
    """The decode-level classes alone (no valid-but-hostile payloads): every one received is dropped and counted,
    only the good targets are accepted. (A payload over the transport's RX_MAX_MESSAGE_BYTES is usually refused
    by Zenoh before the link and the link reconnects; when it does arrive the link drops it as oversize.)"""
    t, w = world_hover
    hover = t.hover_ned_m
    seq, pub_t = 1, 0.0
    good = Obstacle("target", (round(hover[0] + 5.0, 2), round(hover[1], 2), round(hover[2], 2)), (0.0, 0.0, 0.0))
    w.put(corpus.WorldKey.TARGET, encode_target(seq, pub_t, good), until_connected=True)
    before = t.fingerprint()
    rng = random.Random(13)
    c0 = w.link.counters()
    faults = [f for f in corpus.WorldFault if f not in VALID_BUT_HOSTILE] * ROUNDS
    delivered = good_puts = 0
    for fault in faults:
        seq, pub_t = seq + 1, pub_t + 0.02
        case = corpus.world_payload(rng, fault, corpus.WorldNow(seq, pub_t, hover))
        if w.put_hostile(case.key, case.payload):
            delivered += 1
        else:  # the transport refused it: wait for the reconnection with a good target
            seq, pub_t = seq + 1, pub_t + 0.02
            w.put(corpus.WorldKey.TARGET, encode_target(seq, pub_t, good), until_connected=True)
            good_puts += 1
        t.step(2)
    held = w.link.snapshot(w.now_s).target

    def delta(*keys):
        c1 = w.link.counters()
        return sum(c1[k] - c0.get(k, 0) for k in keys)

    def drops():
        return delta(*(d.value for d in Drop if d not in REPEATS))

    # A link that decodes big payloads within a budget may still hold the last ones: give it steps to finish.
    for _ in range(SETTLE_STEPS):
        if drops() >= delivered:
            break
        t.step(1)
    assert t.crashes == 0, t.crash_log
    assert delivered >= len(faults) - ROUNDS  # only HUGE_ARRAY is over the transport's limit
    assert delta("target_accepted", "obstacles_accepted") == good_puts, str(w.link.counters())
    assert drops() >= delivered, str(w.link.counters())
    assert held == good
    assert changes(before, t.fingerprint()) == []
    assert survival_failures(t, BatchResult()) == []
