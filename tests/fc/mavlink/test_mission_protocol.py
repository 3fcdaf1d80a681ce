"""Mission protocol: upload / download / clear / set current as PX4 answers them; refusals keep the old mission."""

from __future__ import annotations

import math
import os
from dataclasses import fields

import pytest

from fc.contracts.geometry import geodetic_to_ned
from fc.estimation.estimator import HomeOrigin
from fc.flight.mission import MissionItem, MissionResult, MissionState, MissionType
from fc.flight.mission_store import MissionStore
from fc.mavlink.mission_protocol import (
    MISSION_MODE_ACTIVE,
    MISSION_MODE_SUSPENDED,
    TOTAL_NO_MISSION,
    MissionProtocol,
    OutAck,
    OutCount,
    OutCurrent,
    OutItem,
    OutItemReached,
    OutRequestInt,
    OutStatusText,
)

NAN = math.nan
GCS = (255, 190)  # QGC
API = (245, 190)  # MAVSDK
R = MissionResult
HOME = HomeOrigin()
LAT0, LON0 = round(HOME.lat_deg * 1e7), round(HOME.lon_deg * 1e7)


def waypoints(n: int, alt: float = 10.0, dlat: int = 1000) -> list[MissionItem]:
    """n waypoints as MAVSDK's mission_raw sends them: frame 6, hold 1, radius 1, pass 1, yaw NaN; first current."""
    return [MissionItem(i, 6, 16, int(i == 0), 1, 1.0, 1.0, 1.0, NAN, LAT0 + dlat * (i + 1), LON0, alt)
            for i in range(n)]


def upload(proto: MissionProtocol, items: list[MissionItem], sender=GCS, t: float = 0.0) -> list:
    """Answer every MISSION_REQUEST_INT with the item it asks for; the final outputs come back."""
    out = proto.on_count(sender, len(items), 0, t)
    while len(out) == 1 and isinstance(out[0], OutRequestInt):
        assert (out[0].target_system, out[0].target_component) == sender
        out = proto.on_item(sender, items[out[0].seq], t)
    return out


def download(proto: MissionProtocol, sender=GCS, mission_type: int = 0, t: float = 0.0) -> list[MissionItem]:
    out = proto.on_request_list(sender, mission_type, t)
    assert len(out) == 1 and isinstance(out[0], OutCount) and out[0].mission_type == mission_type
    got = []
    for seq in range(out[0].count):
        (answer,) = proto.on_request(sender, seq, mission_type, t)
        assert isinstance(answer, OutItem) and (answer.target_system, answer.target_component) == sender
        got.append(answer.item)
    assert proto.on_ack(sender, R.ACCEPTED, mission_type, t) == []
    return got


@pytest.fixture
def proto() -> MissionProtocol:
    return MissionProtocol(MissionStore())


@pytest.fixture
def with_old(proto) -> tuple[MissionProtocol, list[MissionItem]]:
    """A protocol whose store already holds a two-item mission."""
    old = waypoints(2, alt=20.0)
    assert upload(proto, old)[0] == OutAck(*GCS, R.ACCEPTED, 0)
    return proto, old


def acks(out: list) -> list[OutAck]:
    return [o for o in out if isinstance(o, OutAck)]


# ---------------------------------------------------------------------- upload and download
def test_upload_of_four_waypoints_then_download_returns_the_same_items(proto):
    items = waypoints(4)
    # WHEN the GCS sends MISSION_COUNT 4
    first = proto.on_count(GCS, 4, 0, 0.0)
    # THEN we ask for item 0 with MISSION_REQUEST_INT (MAVSDK refuses the legacy MISSION_REQUEST)
    assert first == [OutRequestInt(*GCS, 0, 0)]
    requested = [0]
    out = first
    while isinstance(out[0], OutRequestInt):
        out = proto.on_item(GCS, items[out[0].seq], 0.1)
        if isinstance(out[0], OutRequestInt):
            requested.append(out[0].seq)
    assert requested == [0, 1, 2, 3]
    assert out == [OutAck(*GCS, R.ACCEPTED, 0), OutCurrent(0, 4, MissionState.NOT_STARTED, MISSION_MODE_SUSPENDED)]
    assert proto.store.items() == tuple(items) and proto.store.version == 1 and proto.uploading is None
    # AND a download returns the same items (NaN yaw included), current flag on the current item
    assert download(proto, API) == items


def test_download_answers_the_legacy_request_too_and_marks_the_current_item(with_old):
    proto, old = with_old
    assert proto.store.set_current(1)
    (count,) = proto.on_request_list(API, 0, 0.0)
    assert count == OutCount(*API, 2, 0)
    # on_request serves both MISSION_REQUEST_INT and MISSION_REQUEST; it answers with MISSION_ITEM_INT
    (a,) = proto.on_request(API, 0, 0, 0.1)
    (b,) = proto.on_request(API, 1, 0, 0.2)
    (again,) = proto.on_request(API, 1, 0, 0.3)  # the client retried: answered again
    assert (a.item.current, b.item.current) == (0, 1) and again == b
    assert b.item.x == old[1].x and b.item.z == old[1].z
    assert proto.on_ack(API, R.ACCEPTED, 0, 0.4) == [] and proto.downloading == ()
    assert proto.on_request(API, 0, 0, 0.5) == []  # after the ACK: nothing (PX4 ignores stray requests)


def test_download_of_a_seq_past_the_count_ends_with_invalid_sequence(with_old):
    proto, _ = with_old
    proto.on_request_list(API, 0, 0.0)
    assert proto.on_request(API, 2, 0, 0.1) == [OutAck(*API, R.INVALID_SEQUENCE, 0)]
    assert proto.downloading == ()


def test_download_is_a_snapshot_unaffected_by_an_upload_in_between(with_old):
    proto, old = with_old
    proto.on_request_list(API, 0, 0.0)
    (first,) = proto.on_request(API, 0, 0, 0.1)
    assert upload(proto, waypoints(3, alt=50.0), GCS, 0.2)[0].type is R.ACCEPTED
    (second,) = proto.on_request(API, 1, 0, 0.3)
    assert [first.item.z, second.item.z] == [old[0].z, old[1].z]
    assert [it.z for it in download(proto, API)] == [50.0] * 3


def test_empty_mission_download_answers_count_zero(proto):
    assert proto.on_request_list(GCS, 0, 0.0) == [OutCount(*GCS, 0, 0)]
    assert proto.downloading == ()


def test_a_silent_download_is_dropped_after_the_protocol_timeout(with_old):
    proto, _ = with_old
    proto.on_request_list(API, 0, 0.0)
    proto.on_request(API, 0, 0, 1.0)
    assert proto.tick(5.9) == [] and proto.downloading == (API,)
    assert proto.tick(6.0) == [OutStatusText(4, "Mission download timed out")]
    assert proto.downloading == () and proto.on_request(API, 1, 0, 6.1) == []


# ---------------------------------------------------------------------- refusals keep the old mission
BAD = {
    "NaN latitude": (dict(x=NAN), R.INVALID_PARAM5_X),
    "NaN altitude": (dict(z=NAN), R.INVALID_PARAM7),
    "longitude out of range": (dict(y=1_800_000_001), R.INVALID_PARAM6_Y),
    "unsupported command": (dict(command=17), R.UNSUPPORTED),  # NAV_LOITER_UNLIM
    "wrong frame": (dict(frame=1), R.UNSUPPORTED_FRAME),  # LOCAL_NED
    "negative hold time": (dict(param1=-2.0), R.INVALID_PARAM1),
}


@pytest.mark.parametrize(("change", "result"), BAD.values(), ids=BAD.keys())
def test_an_invalid_item_mid_upload_is_refused_and_the_old_mission_is_kept(with_old, change, result):
    proto, old = with_old
    version = proto.store.version
    items = waypoints(4)
    bad = MissionItem(**{**items[2].to_fields(), **change})
    # GIVEN an upload of 4 whose item 2 is bad
    proto.on_count(GCS, 4, 0, 1.0)
    proto.on_item(GCS, items[0], 1.1)
    proto.on_item(GCS, items[1], 1.2)
    # WHEN item 2 arrives
    out = proto.on_item(GCS, bad, 1.3)
    # THEN the MISSION_ACK carries its result, and nothing changed
    assert acks(out) == [OutAck(*GCS, result, 0)]
    assert any(isinstance(o, OutStatusText) for o in out)
    assert proto.store.items() == tuple(old) and proto.store.version == version and proto.uploading is None
    assert acks(proto.on_item(GCS, items[3], 1.4)) == [OutAck(*GCS, R.ERROR, 0)]  # the transfer is over
    assert download(proto) == old


def test_a_repeated_item_rerequests_the_expected_one(proto):
    items = waypoints(3)
    proto.on_count(GCS, 3, 0, 0.0)
    proto.on_item(GCS, items[0], 0.1)
    assert proto.on_item(GCS, items[1], 0.2) == [OutRequestInt(*GCS, 2, 0)]
    assert proto.on_item(GCS, items[0], 0.3) == [OutRequestInt(*GCS, 2, 0)]  # a late duplicate
    assert acks(proto.on_item(GCS, items[2], 0.4)) == [OutAck(*GCS, R.ACCEPTED, 0)]
    assert proto.store.items() == tuple(items)


@pytest.mark.parametrize("seq", [2, 7], ids=["skipped ahead", "past the count"])
def test_an_item_ahead_of_the_expected_one_ends_the_upload_with_invalid_sequence(with_old, seq):
    proto, old = with_old
    items = waypoints(4)
    proto.on_count(GCS, 4, 0, 0.0)
    proto.on_item(GCS, items[0], 0.1)
    out = proto.on_item(GCS, MissionItem(**{**items[1].to_fields(), "seq": seq}), 0.2)
    assert acks(out) == [OutAck(*GCS, R.INVALID_SEQUENCE, 0)]
    assert proto.store.items() == tuple(old) and proto.uploading is None


def test_an_item_of_another_mission_type_ends_the_upload_with_error(with_old):
    proto, old = with_old
    proto.on_count(GCS, 2, 0, 0.0)
    out = proto.on_item(GCS, MissionItem(**{**waypoints(1)[0].to_fields(), "mission_type": 1}), 0.1)
    assert acks(out) == [OutAck(*GCS, R.ERROR, 0)] and proto.store.items() == tuple(old)


def test_a_silent_client_is_asked_again_every_half_second_then_the_upload_is_cancelled(with_old):
    proto, old = with_old
    assert proto.on_count(GCS, 4, 0, 10.0) == [OutRequestInt(*GCS, 0, 0)]
    assert proto.tick(10.49) == []
    # THEN 9 re-requests of item 0, one per 0.5 s of silence
    for k in range(1, 10):
        assert proto.tick(10.0 + 0.5 * k) == [OutRequestInt(*GCS, 0, 0)], k
        assert proto.tick(10.0 + 0.5 * k + 0.25) == []
    # AND at the tenth silence (5 s, PX4's protocol timeout) the upload is cancelled
    out = proto.tick(15.0)
    assert acks(out) == [OutAck(*GCS, R.OPERATION_CANCELLED, 0)]
    assert OutStatusText(2, "Mission upload timed out") in out
    assert proto.uploading is None and proto.store.items() == tuple(old)
    assert proto.tick(20.0) == []


def test_progress_resets_the_retries(proto):
    items = waypoints(2)
    proto.on_count(GCS, 2, 0, 0.0)
    for k in range(1, 10):
        assert proto.tick(0.5 * k) == [OutRequestInt(*GCS, 0, 0)]
    assert proto.on_item(GCS, items[0], 4.7) == [OutRequestInt(*GCS, 1, 0)]
    for k in range(1, 10):
        assert proto.tick(4.7 + 0.5 * k) == [OutRequestInt(*GCS, 1, 0)]
    assert acks(proto.on_item(GCS, items[1], 9.3)) == [OutAck(*GCS, R.ACCEPTED, 0)]


def test_count_again_before_any_item_repeats_the_first_request(proto):
    proto.on_count(GCS, 3, 0, 0.0)
    assert proto.on_count(GCS, 3, 0, 0.6) == [OutRequestInt(*GCS, 0, 0)]  # our request was lost
    assert acks(upload(proto, waypoints(3), GCS, 1.0)) == [OutAck(*GCS, R.ACCEPTED, 0)]


def test_count_again_mid_upload_restarts_it(with_old):
    proto, old = with_old
    items = waypoints(3)
    proto.on_count(GCS, 3, 0, 0.0)
    proto.on_item(GCS, items[0], 0.1)
    assert proto.on_count(GCS, 2, 0, 0.2) == [OutRequestInt(*GCS, 0, 0)]
    assert proto.store.items() == tuple(old)  # the partial upload never touched the store
    assert proto.on_item(GCS, items[0], 0.3) == [OutRequestInt(*GCS, 1, 0)]
    assert acks(proto.on_item(GCS, items[1], 0.4)) == [OutAck(*GCS, R.ACCEPTED, 0)]
    assert proto.store.items() == tuple(items[:2])


def test_the_client_cancelling_keeps_the_old_mission(with_old):
    proto, old = with_old
    proto.on_count(GCS, 4, 0, 0.0)
    proto.on_item(GCS, waypoints(4)[0], 0.1)
    assert proto.on_ack(GCS, R.OPERATION_CANCELLED, 0, 0.2) == []
    assert proto.uploading is None and proto.store.items() == tuple(old)
    assert acks(proto.on_item(GCS, waypoints(4)[1], 0.3)) == [OutAck(*GCS, R.ERROR, 0)]


def test_the_last_item_again_after_the_ack_gets_the_ack_again(with_old):
    proto, old = with_old
    assert proto.on_item(GCS, old[1], 1.0) == [OutAck(*GCS, R.ACCEPTED, 0)]  # our ACK was lost
    assert acks(proto.on_item(GCS, old[0], 1.1)) == [OutAck(*GCS, R.ERROR, 0)]
    assert proto.store.version == 1


def test_an_item_without_an_upload_is_an_error(proto):
    out = proto.on_item(API, waypoints(1)[0], 0.0)
    assert acks(out) == [OutAck(*API, R.ERROR, 0)] and proto.store.items() == ()


# ---------------------------------------------------------------------- clear, count 0, capacity
def test_clear_all_clears_and_acknowledges(with_old):
    proto, _ = with_old
    out = proto.on_clear_all(API, 0, 0.0)
    assert out == [OutAck(*API, R.ACCEPTED, 0),
                   OutCurrent(0, TOTAL_NO_MISSION, MissionState.NO_MISSION, MISSION_MODE_SUSPENDED)]
    assert proto.store.items() == () and proto.store.version == 2
    assert proto.on_clear_all(API, MissionType.ALL, 0.1)[0] == OutAck(*API, R.ACCEPTED, MissionType.ALL)


def test_count_zero_clears_the_mission(with_old):
    proto, _ = with_old
    out = proto.on_count(GCS, 0, 0, 0.0)
    assert out[0] == OutAck(*GCS, R.ACCEPTED, 0) and proto.store.items() == () and proto.uploading is None


def test_more_items_than_the_capacity_is_no_space_and_changes_nothing():
    proto = MissionProtocol(MissionStore(capacity=3))
    upload(proto, waypoints(2))
    assert acks(proto.on_count(GCS, 4, 0, 0.0)) == [OutAck(*GCS, R.NO_SPACE, 0)]
    assert proto.uploading is None and proto.store.count() == 2
    assert acks(upload(proto, waypoints(3))) == [OutAck(*GCS, R.ACCEPTED, 0)]
    assert acks(MissionProtocol(MissionStore()).on_count(GCS, 501, 0, 0.0)) == [OutAck(*GCS, R.NO_SPACE, 0)]


def test_unknown_mission_types_are_invalid(proto):
    assert proto.on_count(GCS, 2, 7, 0.0) == [OutAck(*GCS, R.INVALID, 7)]
    assert proto.on_count(GCS, 2, MissionType.ALL, 0.0) == [OutAck(*GCS, R.INVALID, MissionType.ALL)]
    assert proto.on_request_list(GCS, 9, 0.0) == [OutAck(*GCS, R.INVALID, 9)]
    assert proto.on_clear_all(GCS, 9, 0.0) == [OutAck(*GCS, R.INVALID, 9)]


# ---------------------------------------------------------------------- two ground stations
def test_a_second_sender_is_denied_while_an_upload_runs(with_old):
    proto, old = with_old
    items = waypoints(3)
    proto.on_count(GCS, 3, 0, 0.0)
    proto.on_item(GCS, items[0], 0.1)
    # WHEN MAVSDK tries to upload, send an item or clear meanwhile THEN DENIED, and nothing changes
    assert proto.on_count(API, 2, 0, 0.2) == [OutAck(*API, R.DENIED, 0)]
    assert proto.on_item(API, items[1], 0.3) == [OutAck(*API, R.DENIED, 0)]
    assert proto.on_clear_all(API, 0, 0.4) == [OutAck(*API, R.DENIED, 0)]
    assert proto.uploading == GCS and proto.store.items() == tuple(old)
    # AND it can read the old mission meanwhile, and upload once the first upload is done
    assert download(proto, API, t=0.5) == old
    assert proto.on_item(GCS, items[1], 0.6) == [OutRequestInt(*GCS, 2, 0)]
    assert acks(proto.on_item(GCS, items[2], 0.7)) == [OutAck(*GCS, R.ACCEPTED, 0)]
    assert acks(upload(proto, waypoints(2, alt=30.0), API, 0.8)) == [OutAck(*API, R.ACCEPTED, 0)]


def test_a_request_list_from_the_uploader_abandons_its_upload(with_old):
    proto, old = with_old
    proto.on_count(GCS, 3, 0, 0.0)
    assert proto.on_request_list(GCS, 0, 0.1) == [OutCount(*GCS, 2, 0)]
    assert proto.uploading is None and proto.store.items() == tuple(old)


# ---------------------------------------------------------------------- fence and rally
@pytest.mark.parametrize("mission_type", [MissionType.FENCE, MissionType.RALLY])
def test_fence_and_rally_are_empty_and_refuse_uploads(with_old, mission_type):
    proto, old = with_old
    assert proto.on_request_list(GCS, mission_type, 0.0) == [OutCount(*GCS, 0, mission_type)]
    assert download(proto, API, mission_type) == []
    assert acks(proto.on_count(GCS, 3, mission_type, 0.1)) == [OutAck(*GCS, R.UNSUPPORTED, mission_type)]
    assert proto.on_count(GCS, 0, mission_type, 0.2) == [OutAck(*GCS, R.ACCEPTED, mission_type)]
    assert proto.on_clear_all(GCS, mission_type, 0.3) == [OutAck(*GCS, R.ACCEPTED, mission_type)]
    assert proto.uploading is None and proto.store.items() == tuple(old)


# ---------------------------------------------------------------------- set current, MISSION_CURRENT
def test_set_current_answers_mission_current_and_refuses_out_of_range(with_old):
    proto, _ = with_old
    assert proto.on_set_current(API, 1, 0.0) == [OutCurrent(1, 2, MissionState.NOT_STARTED, MISSION_MODE_SUSPENDED)]
    out = proto.on_set_current(API, 2, 0.1)
    assert out[0] == OutCurrent(1, 2, MissionState.NOT_STARTED, MISSION_MODE_SUSPENDED)
    assert isinstance(out[1], OutStatusText) and proto.store.current_seq == 1


def geo(lat, lon, alt):
    return geodetic_to_ned(lat, lon, alt, HOME.lat_deg, HOME.lon_deg, HOME.alt_m)


def test_set_current_moves_the_runner_that_flies_the_mission(proto):
    upload(proto, waypoints(4))
    store = proto.store
    runner = store.start_runner(HOME.alt_m, geo, 1.0)
    assert store.runner is runner and runner.current_seq == 0
    proto.on_set_current(GCS, 3, 0.0)
    assert runner.current_seq == 3 and runner.update(0.0, (0.0, 0.0, -10.0), False).seq == 3


def test_mission_state_follows_px4(proto):
    store = proto.store
    assert proto.current_message() == OutCurrent(0, TOTAL_NO_MISSION, MissionState.NO_MISSION, MISSION_MODE_SUSPENDED)
    upload(proto, waypoints(2))
    assert store.mission_state() is MissionState.NOT_STARTED
    runner = store.start_runner(HOME.alt_m, geo, 1.0)
    store.mission_mode_active = True
    assert proto.current_message() == OutCurrent(0, 2, MissionState.ACTIVE, MISSION_MODE_ACTIVE)
    p0 = geo(*(v * 1e-7 for v in (store.items()[0].x, store.items()[0].y)), HOME.alt_m + 10.0)
    assert runner.update(1.0, p0, False).reached == ()  # inside; MAVSDK's 1 s hold starts
    assert runner.update(2.0, p0, False).reached == (0,)
    store.mission_mode_active = False  # e.g. switched to Hold
    assert proto.current_message() == OutCurrent(1, 2, MissionState.PAUSED, MISSION_MODE_SUSPENDED)
    store.mission_mode_active = True
    p1 = geo(*(v * 1e-7 for v in (store.items()[1].x, store.items()[1].y)), HOME.alt_m + 10.0)
    runner.update(3.0, p1, False)
    assert runner.update(4.0, p1, False).finished
    assert proto.current_message() == OutCurrent(1, 2, MissionState.COMPLETE, MISSION_MODE_ACTIVE)
    # a new mission detaches the runner: the controller starts a new one on it
    upload(proto, waypoints(3))
    assert store.runner is None and store.mission_state() is MissionState.ACTIVE and store.current_seq == 0


def test_the_store_holds_only_complete_valid_missions():
    store = MissionStore(capacity=2)
    with pytest.raises(ValueError):
        store.replace(waypoints(3))
    with pytest.raises(ValueError):
        store.replace([MissionItem(**{**waypoints(1)[0].to_fields(), "z": NAN})])
    with pytest.raises(ValueError):
        store.replace(waypoints(2)[1:])
    assert store.items() == () and store.version == 0
    items = waypoints(2)
    store.replace([MissionItem(**{**items[0].to_fields(), "current": 0}),
                   MissionItem(**{**items[1].to_fields(), "current": 1})])
    assert store.current_seq == 1 and store.items(MissionType.FENCE) == ()


# ---------------------------------------------------------------------- the wire
def test_messages_map_field_for_field_onto_pymavlink_both_ways():
    """A tiny link adapter: GCS messages packed by pymavlink, decoded, fed in; our answers packed and decoded."""
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink.dialects.v20 import common as mavlink2

    gcs_tx = mavlink2.MAVLink(None, srcSystem=GCS[0], srcComponent=GCS[1])
    fc_tx = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)

    def wire(msg, tx):
        rx = mavlink2.MAVLink(None)
        rx.robust_parsing = True
        (decoded,) = rx.parse_buffer(msg.pack(tx))
        assert decoded.get_type() == msg.get_type() and decoded.get_srcSystem() == tx.srcSystem
        return decoded

    classes = {OutRequestInt: mavlink2.MAVLink_mission_request_int_message,
               OutCount: mavlink2.MAVLink_mission_count_message,
               OutAck: mavlink2.MAVLink_mission_ack_message,
               OutCurrent: mavlink2.MAVLink_mission_current_message,
               OutItemReached: mavlink2.MAVLink_mission_item_reached_message}

    def to_mavlink(out):
        if isinstance(out, OutItem):
            return mavlink2.MAVLink_mission_item_int_message(out.target_system, out.target_component,
                                                              **out.item.to_fields())
        if isinstance(out, OutStatusText):
            return mavlink2.MAVLink_statustext_message(out.severity, out.text.encode(), 0, 0)
        return classes[type(out)](**{f.name: getattr(out, f.name) for f in fields(out)})

    def send(out_list):
        decoded = [wire(to_mavlink(o), fc_tx) for o in out_list]
        for o, d in zip(out_list, decoded):
            if isinstance(o, OutItem):
                assert (d.target_system, d.target_component) == (o.target_system, o.target_component)
                assert MissionItem.from_fields(d) == o.item
            elif isinstance(o, OutStatusText):
                assert (d.severity, d.text) == (o.severity, o.text)
            else:
                assert all(getattr(d, f.name) == getattr(o, f.name) for f in fields(o)), (o, d)
        return decoded

    proto = MissionProtocol(MissionStore())
    items = waypoints(3)
    # upload: the GCS's MISSION_COUNT and MISSION_ITEM_INTs go through pymavlink into the protocol
    m = wire(mavlink2.MAVLink_mission_count_message(1, 1, len(items), 0), gcs_tx)
    answers = send(proto.on_count((m.get_srcSystem(), m.get_srcComponent()), m.count, m.mission_type, 0.0))
    while answers[0].get_type() == "MISSION_REQUEST_INT":
        req = answers[0]
        assert (req.target_system, req.target_component) == GCS
        msg = wire(mavlink2.MAVLink_mission_item_int_message(1, 1, **items[req.seq].to_fields()), gcs_tx)
        answers = send(proto.on_item((msg.get_srcSystem(), msg.get_srcComponent()), MissionItem.from_fields(msg),
                                     0.1))
    assert [a.get_type() for a in answers] == ["MISSION_ACK", "MISSION_CURRENT"]
    assert answers[0].type == mavlink2.MAV_MISSION_ACCEPTED and answers[1].total == 3
    # download, each reply through pymavlink; NaN yaw and degE7 survive the float32 / int32 wire
    got = []
    (count,) = send(proto.on_request_list(GCS, 0, 0.2))
    for seq in range(count.count):
        (it,) = send(proto.on_request(GCS, seq, 0, 0.3))
        got.append(MissionItem.from_fields(it))
    assert got == items and math.isnan(got[0].param4)
    # the broadcast messages and a refusal
    send([OutItemReached(2), OutStatusText(2, "Mission upload timed out"), proto.current_message()])
    (refusal,) = send(acks(proto.on_count(API, 600, 0, 0.4)))
    assert refusal.type == mavlink2.MAV_MISSION_NO_SPACE and (refusal.target_system, refusal.target_component) == API
