"""Random datagrams and mutated valid frames on the GCS and API links, mid-hover (reliability-notes R1).

Each batch (QUADSITL_HOSTILE_N datagrams, the issue's 10^5 by default) comes from an attacker's socket
(another port, another sysid) or from the legitimate client's own socket; afterwards nothing the fc holds
has changed, the hover held, and both real clients still get telemetry and answers.
"""

import random

import pytest

from sim.app.fuzz import corpus
from sim.app.fuzz.target import ATTACKER_SYSID, CLIENT_COMPID, batch_size, survival_failures

N = batch_size()
LINKS = ("gcs", "api")
SOURCES = ("attacker", "peer")
SEEDS = {(link, source): 1000 + 10 * i + j for i, link in enumerate(LINKS) for j, source in enumerate(SOURCES)}

def sysid_of(t, link, source):
    return ATTACKER_SYSID if source == "attacker" else t.peer_of(link)[0].mav.srcSystem


def hostile_mutations(rng, frames, n, source):
    """n mutated frames; from the client's own socket without those that still hold an intact frame."""
    if source == "peer":
        return corpus.mutated_foreign_frames(rng, frames, n)
    return (f for _kind, f in corpus.mutated_frames(rng, frames, n))


@pytest.mark.parametrize("source", SOURCES)
@pytest.mark.parametrize("link", LINKS)
def test_random_datagrams_change_nothing(hovering, link, source):
    rng = random.Random(SEEDS[link, source])
    res = hovering.run_batch(corpus.random_datagrams(rng, N), hovering.sender(link, source))
    assert res.sent == N
    assert sum(v for k, v in res.drops.items() if k.startswith(link)) > 0  # the garbage was seen and dropped
    assert survival_failures(hovering, res) == []


@pytest.mark.parametrize("source", SOURCES)
@pytest.mark.parametrize("link", LINKS)
def test_mutated_valid_frames_change_nothing(hovering, link, source):
    rng = random.Random(SEEDS[link, source] + 1)
    frames = corpus.valid_frames(corpus.Packer(sysid_of(hovering, link, source), CLIENT_COMPID))
    res = hovering.run_batch(hostile_mutations(rng, frames, N, source), hovering.sender(link, source))
    assert res.sent == N
    assert survival_failures(hovering, res) == []
