"""fc.links.udp.MavUdpLink over real loopback sockets: framing, length, protocol and source checks, drop counters."""

import json
import struct

import pytest
from link_rig import ARM, AUTOPILOT_VERSION, REQUEST_MESSAGE, Rig, acks

from fc.contracts.link_drops import Drop
from fc.contracts.mav import mav


@pytest.fixture
def rig(tmp_path):
    r = Rig(tmp_path)
    yield r
    r.close()


def with_payload(frame: bytes, payload: bytes, msg_cls) -> bytes:
    """A MAVLink 2 frame re-built around `payload` with a valid CRC (the header's length updated)."""
    header = bytearray(frame[:10])
    header[1] = len(payload)
    crc = mav.x25crc(bytes(header[1:]) + payload)
    crc.accumulate(bytes((msg_cls.crc_extra,)))
    return bytes(header) + payload + struct.pack("<H", crc.crc)


def test_mavlink1_command_gets_no_ack_and_no_action(rig):
    gcs = rig.client()
    gcs.command(ARM, 1.0, v1=True)
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)  # the same link still answers MAVLink 2
    rig.ack(gcs, REQUEST_MESSAGE)
    assert not acks(gcs, ARM) and not rig.fc.armed
    assert rig.gcs_link.drops[Drop.MAVLINK1] == 1


def test_mavlink1_may_be_accepted_by_policy(tmp_path):
    rig = Rig(tmp_path, accept_mavlink1=True)
    try:
        gcs = rig.client()
        gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION, v1=True)
        assert rig.ack(gcs, REQUEST_MESSAGE).result == mav.MAV_RESULT_ACCEPTED
    finally:
        rig.close()


def test_payload_longer_than_the_definition_is_refused(rig):
    gcs = rig.client()
    msg = mav.MAVLink_command_long_message(1, 1, ARM, 0, 1, 0, 0, 0, 0, 0, 0)
    frame = gcs.frame(msg)
    full = msg.get_payload() + bytes(40)
    gcs.send_raw(with_payload(frame, full, mav.MAVLink_command_long_message))
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
    rig.ack(gcs, REQUEST_MESSAGE)
    assert not acks(gcs, ARM) and not rig.fc.armed
    assert rig.gcs_link.drops[Drop.OVERLONG] == 1


def test_a_full_length_payload_with_extensions_is_accepted(rig):
    gcs = rig.client()
    msg = mav.MAVLink_command_long_message(1, 1, REQUEST_MESSAGE, 0, AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
    frame = gcs.frame(msg)
    payload = msg.get_payload()
    size = mav.MAVLink_command_long_message.unpacker.size
    gcs.send_raw(with_payload(frame, payload + bytes(size - len(payload)), mav.MAVLink_command_long_message))
    assert rig.ack(gcs, REQUEST_MESSAGE).result == mav.MAV_RESULT_ACCEPTED
    assert rig.gcs_link.drops[Drop.OVERLONG] == 0


@pytest.mark.parametrize("junk", [
    bytes((0xFD, 255, 0, 0, 0, 255, 190, 76, 0, 0)),  # a header claiming a 255-byte payload
    "truncated",  # the first 20 bytes of a valid COMMAND_LONG
])
def test_a_partial_frame_never_swallows_the_next_datagram(rig, junk):
    gcs = rig.client()
    for i in range(20):
        if junk == "truncated":
            gcs.send_raw(gcs.frame(mav.MAVLink_command_long_message(1, 1, ARM, 0, 1, 0, 0, 0, 0, 0, 0))[:20])
        else:
            gcs.send_raw(junk)
        gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION, i)
        ack = rig.ack(gcs, REQUEST_MESSAGE)
        assert ack.result == mav.MAV_RESULT_ACCEPTED
    assert len(acks(gcs, REQUEST_MESSAGE)) == 20 and not rig.fc.armed
    assert rig.gcs_link.drops[Drop.TRUNCATED] == 20


def test_unknown_message_ids_are_dropped(rig):
    gcs = rig.client()
    frame = bytes((0xFD, 4, 0, 0, 0, 255, 190)) + (704239).to_bytes(3, "little") + bytes(4) + bytes(2)
    gcs.send_raw(frame)
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
    rig.ack(gcs, REQUEST_MESSAGE)
    assert rig.gcs_link.drops[Drop.UNKNOWN] == 1


def test_garbage_from_another_port_does_not_move_the_peer(rig):
    gcs = rig.client()
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
    rig.ack(gcs, REQUEST_MESSAGE)
    pinned = rig.gcs_link.peer
    intruder = rig.client()
    intruder.send_raw(b"\x00\xfd\x09garbag")
    rig.pump()
    assert rig.gcs_link.peer == pinned
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)  # the real GCS keeps its replies and telemetry
    rig.ack(gcs, REQUEST_MESSAGE)
    assert not intruder.read()


def test_a_frame_from_another_system_on_another_port_is_dropped_and_gets_nothing(rig):
    gcs = rig.client()
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
    rig.ack(gcs, REQUEST_MESSAGE)
    intruder = rig.client(sysid=7)
    intruder.command(ARM, 1.0)
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
    rig.ack(gcs, REQUEST_MESSAGE)
    assert not intruder.read() and not rig.fc.armed
    assert rig.gcs_link.drops[Drop.FOREIGN] == 1
    assert rig.gcs_link.peer == ("127.0.0.1", gcs.port)


def test_the_configured_system_may_move_the_peer(rig):
    old = rig.client()
    old.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
    rig.ack(old, REQUEST_MESSAGE)
    new = rig.client(sysid=255)  # the GCS restarted on a new port
    new.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
    rig.ack(new, REQUEST_MESSAGE)
    assert rig.gcs_link.peer == ("127.0.0.1", new.port)


def test_drops_are_told_once_per_class_as_statustext(rig):
    gcs = rig.client()
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION, v1=True)
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION, v1=True)
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
    rig.ack(gcs, REQUEST_MESSAGE)
    rig.server._hb_due = 0.0  # the next tick is a heartbeat tick (the 1 Hz report)
    rig.wait_for(gcs, lambda m: m.get_type() == "HEARTBEAT")
    texts = [m.text for m in gcs.seen if m.get_type() == "STATUSTEXT"]
    assert texts == ["Link gcs: dropped 2 mavlink1 frame(s)"]
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION, v1=True)
    rig.server._hb_due = 0.0
    rig.wait_for(gcs, lambda m: m.get_type() == "HEARTBEAT")
    rig.pump(0.0)
    assert sum("mavlink1" in m.text for m in gcs.seen if m.get_type() == "STATUSTEXT") == 1
    assert rig.gcs_link.drop_counts() == {"mavlink1": 3}


def test_drop_counters_go_to_the_stats_file(rig, tmp_path):
    from fc.__main__ import write_stats

    class _Loop:
        class stats:  # noqa: N801 - the FcLoop.stats shape
            steps = overruns = late = no_state = sim_connects = sim_losses = world_errors = 0
            intervals_s = ()

        fc = rig.fc
        ekf = None  # on truth

    gcs = rig.client()
    gcs.command(ARM, 1.0, v1=True)
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
    rig.ack(gcs, REQUEST_MESSAGE)
    out = tmp_path / "stats.json"
    write_stats(str(out), _Loop(), None, (rig.gcs_link, rig.api_link))
    links = json.loads(out.read_text())["links"]
    assert links["gcs"] == {"rx": 1, "drops": {"mavlink1": 1}} and links["api"] == {"rx": 0, "drops": {}}


def test_unknown_message_ids_may_be_passed_by_policy(tmp_path):
    rig = Rig(tmp_path, accept_unknown=True)
    try:
        gcs = rig.client()
        gcs.send_raw(bytes((0xFD, 4, 0, 0, 0, 255, 190)) + (704239).to_bytes(3, "little") + bytes(6))
        gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
        rig.ack(gcs, REQUEST_MESSAGE)
        assert rig.gcs_link.drops[Drop.UNKNOWN] == 0 and rig.server.ignored == {"UNKNOWN_704239": 1}
    finally:
        rig.close()


def test_mav_gcs_sysid_set_live_decides_who_may_move_the_peer(rig):
    from fc.contracts.param_wire import param_id_bytes

    gcs = rig.client(sysid=255)
    gcs.send(mav.MAVLink_param_set_message(1, 1, param_id_bytes("MAV_GCS_SYSID"), 200.0,
                                           mav.MAV_PARAM_TYPE_REAL32))
    rig.wait_for(gcs, lambda m: m.get_type() == "PARAM_VALUE" and m.param_value == 200.0)
    old = rig.client(sysid=255)  # the old ground-station id on a new port: foreign now
    old.command(ARM, 1.0)
    new = rig.client(sysid=200)
    new.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
    rig.ack(new, REQUEST_MESSAGE)
    assert rig.gcs_link.peer == ("127.0.0.1", new.port) and rig.gcs_link.drops[Drop.FOREIGN] == 1
    assert not rig.fc.armed
