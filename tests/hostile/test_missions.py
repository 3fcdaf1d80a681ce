"""Hostile mission uploads (sim.app.fuzz.corpus.hostile_missions), mid-hover with a mission stored.

From an attacker (another port and sysid) nothing changes and the real GCS can still upload. From the GCS
itself a bad upload leaves the stored mission as it was, except where the case is a complete valid upload
in itself (count 0 clears the mission; count 3 with five items stores the first three); the flight never
changes and the links keep working.
"""

import pytest

from fc.contracts.mav import mav
from sim.app.fuzz import corpus
from sim.app.fuzz.target import ATTACKER_SYSID, BatchResult, changes, survival_failures

CASES = list(corpus.hostile_missions())
LEGIT = 2  # items of the legitimate mission
EXPECTED_FROM_GCS = corpus.COMPLETE_UPLOADS


def upload(t, n=LEGIT):
    """A legitimate upload of n waypoints by the GCS; the MISSION_ACK results it got."""
    msgs = [mav.MAVLink_mission_count_message(1, 1, n, mav.MAV_MISSION_TYPE_MISSION)]
    msgs += [corpus.mission_item_int(s, corpus.HOME, d_north_m=3.0 * s) for s in range(n)]
    t.gcs.clear()
    for m in msgs:
        t.gcs.send(m, t.gcs_addr)
        t.step(1)
    t.step(2)
    t.gcs.read()
    return [m.type for m in t.gcs.inbox if m.get_type() == "MISSION_ACK"]


def send_case(t, case, peer):
    for m in case.msgs:
        peer.send(m, t.gcs_addr)
        t.step(1)
    t.step(5)


@pytest.fixture
def with_mission(hovering):
    assert upload(hovering) == [mav.MAV_MISSION_ACCEPTED]
    assert len(hovering.fc.mission.items()) == LEGIT
    return hovering


def test_the_corpus_has_every_mission_fault():
    assert {c.fault for c in CASES} == set(corpus.MissionFault)


def test_hostile_uploads_from_an_attacker_change_nothing(with_mission):
    t = with_mission
    t.attacker.mav.srcSystem = ATTACKER_SYSID
    problems = []
    for case in CASES:
        before = t.fingerprint()
        send_case(t, case, t.attacker)
        problems += [f"{case.fault.name}: changed {c.split(':')[0]}" for c in changes(before, t.fingerprint())]
    assert t.crashes == 0, t.crash_log
    assert problems == [], problems
    assert upload(t) == [mav.MAV_MISSION_ACCEPTED]
    assert survival_failures(t, BatchResult()) == []


def test_hostile_uploads_from_the_gcs_leave_the_mission_and_the_flight_alone(with_mission):
    t = with_mission
    problems = []
    for case in CASES:
        if len(t.fc.mission.items()) != LEGIT:
            assert upload(t) == [mav.MAV_MISSION_ACCEPTED]
        before = t.fingerprint()
        send_case(t, case, t.gcs)
        changed = [c.split(":")[0] for c in changes(before, t.fingerprint())]
        n = len(t.fc.mission.items())
        expected = EXPECTED_FROM_GCS.get(case.fault)
        if expected is None:
            if changed:
                problems.append(f"{case.fault.name}: changed {changed}")
        elif n != expected or set(changed) - {"mission", "mission_current"}:
            problems.append(f"{case.fault.name}: {n} items, changed {changed}")
    assert t.crashes == 0, t.crash_log
    assert problems == [], problems
    assert upload(t) == [mav.MAV_MISSION_ACCEPTED]
    assert survival_failures(t, BatchResult()) == []
