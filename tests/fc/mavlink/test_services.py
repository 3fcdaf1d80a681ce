"""The ground-station services without sockets: what each message is answered with, and on which links."""

import math

import pytest
from fake_link import GCS_COMPID, GCS_SYSID, FakeLink

from fc.config.tree import load_config
from fc.contracts.mav import mav
from fc.contracts.modes import CommandResult
from fc.estimation.estimator import HomeOrigin
from fc.flight.controller import FlightController
from fc.mavlink import builders
from fc.mavlink.ftp import nak_payload
from fc.mavlink.server import GcsServer


@pytest.fixture
def rig():
    gcs, api = FakeLink("gcs"), FakeLink("api", onboard=True)
    fc = FlightController(load_config())
    server = GcsServer(fc, [gcs, api], HomeOrigin(), 1)
    server.sim_link_ok = True
    return server, gcs, api


def command_long(cmd, *params, target=(1, 1)):
    p = list(params) + [0.0] * (7 - len(params))
    return mav.MAVLink_command_long_message(*target, cmd, 0, *p)


def test_a_command_is_acked_to_its_sender_only_and_a_requested_message_follows_the_ack(rig):
    server, gcs, api = rig
    gcs.deliver(command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION))
    server.poll()
    assert gcs.types() == ["COMMAND_ACK", "AUTOPILOT_VERSION"] and api.sent == []
    ack = gcs.sent[0]
    assert (ack.command, ack.result, ack.target_system, ack.target_component) == (
        mav.MAV_CMD_REQUEST_MESSAGE, CommandResult.ACCEPTED, GCS_SYSID, GCS_COMPID)
    assert gcs.sent[1].capabilities == builders.CAPABILITIES


def test_a_command_for_another_component_is_not_answered(rig):
    server, gcs, _ = rig
    gcs.deliver(command_long(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1.0, target=(1, 42)))
    server.poll()
    assert gcs.sent == [] and not server.fc.armed


def test_a_parameter_set_is_echoed_on_every_link(rig):
    server, gcs, api = rig
    name = server.params.names()[0]
    gcs.deliver(mav.MAVLink_param_request_read_message(1, 1, name.encode(), -1))
    server.poll()
    value = gcs.sent[-1]
    assert value.get_type() == "PARAM_VALUE" and api.sent == []
    gcs.deliver(mav.MAVLink_param_set_message(1, 1, name.encode(), value.param_value, value.param_type))
    server.poll()
    assert gcs.types()[-1] == api.types()[-1] == "PARAM_VALUE"


def test_a_mission_upload_is_answered_on_its_link_and_mission_current_on_every_link(rig):
    server, gcs, api = rig
    gcs.deliver(mav.MAVLink_mission_count_message(1, 1, 0, 0))  # count 0: clears, ACCEPTED
    server.poll()
    assert gcs.types() == ["MISSION_ACK", "MISSION_CURRENT"] and api.types() == ["MISSION_CURRENT"]
    gcs.deliver(mav.MAVLink_mission_count_message(1, 1, 2, 0))
    server.poll()
    assert gcs.types()[2:] == ["MISSION_REQUEST_INT"] and api.types() == ["MISSION_CURRENT"]


def test_a_long_text_goes_in_chunks_of_one_id_and_the_next_long_text_takes_the_next_id(rig):
    server, gcs, _ = rig
    text = "x" * 120
    server.statustext(mav.MAV_SEVERITY_INFO, text)
    server.statustext(mav.MAV_SEVERITY_INFO, "short")
    server.statustext(mav.MAV_SEVERITY_INFO, text)
    chunks = [(m.id, m.chunk_seq, len(m.text)) for m in gcs.sent]
    assert chunks[:3] == [(1, 0, 50), (1, 1, 50), (1, 2, 20)]
    assert chunks[3][0] == 0 and gcs.sent[3].text == "short"
    assert [c[0] for c in chunks[4:]] == [2, 2, 2]


def test_a_text_of_exactly_fifty_bytes_is_one_message_and_fifty_one_ends_with_an_empty_chunk():
    msgs, last = builders.statustext(mav.MAV_SEVERITY_INFO, "y" * 50, 7)
    assert len(msgs) == 1 and last == 7
    msgs, last = builders.statustext(mav.MAV_SEVERITY_INFO, "y" * 100, 65535)
    assert last == 1 and [len(m.text) for m in msgs] == [50, 50, 0]


def test_ftp_nak_echoes_session_and_opcode_and_says_file_not_found_for_file_operations():
    req = bytes([7, 0, 3, mav.MAV_FTP_OPCODE_OPENFILERO]) + bytes(8)
    nak = nak_payload(req)
    assert (nak[0] | nak[1] << 8, nak[2], nak[3], nak[5], nak[12]) == (
        8, 3, mav.MAV_FTP_OPCODE_NAK, mav.MAV_FTP_OPCODE_OPENFILERO, mav.MAV_FTP_ERR_FILENOTFOUND)
    assert nak_payload(bytes([0, 0, 0, mav.MAV_FTP_OPCODE_WRITEFILE]) + bytes(8))[12] == mav.MAV_FTP_ERR_FAIL


def test_gcs_link_loss_is_watched_while_armed_and_is_told_once_until_regained(rig):
    server, gcs, _ = rig
    watch = server.gcs_watch
    loss_s = server.fc.cfg.failsafe.gcs_loss_s
    watch.check(1e9)
    assert not watch.lost  # disarmed: not watched
    server.fc.armed = True
    watch.check(0.0)
    gcs.deliver(mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
    server.poll()
    seen = watch.heartbeat_wall_s
    assert seen is not None
    watch.check(seen + loss_s / 2)
    assert not watch.lost
    watch.check(seen + loss_s + 0.1)
    assert watch.lost
    gcs.deliver(mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
    server.poll()
    assert not watch.lost


def test_a_heartbeat_of_a_vehicle_is_not_a_ground_station(rig):
    server, gcs, _ = rig
    gcs.deliver(mav.MAVLink_heartbeat_message(mav.MAV_TYPE_QUADROTOR, mav.MAV_AUTOPILOT_PX4, 0, 0, 0, 3))
    server.poll()
    assert server.gcs_watch.heartbeat_wall_s is None


def test_bad_setpoints_are_counted_once_told_and_dropped(rig):
    server, gcs, _ = rig
    bad = mav.MAVLink_set_position_target_local_ned_message(0, 1, 1, mav.MAV_FRAME_LOCAL_NED, 0, math.nan, 0.0,
                                                            -5.0, 0, 0, 0, 0, 0, 0, 0, 0)
    gcs.deliver(bad)
    gcs.deliver(bad)
    server.poll()
    assert server.rejected == {"setpoint: non-finite value": 2}
    assert [e for e in server.fc.events if "Rejected" in e[1]] == [(mav.MAV_SEVERITY_WARNING,
                                                                    "Rejected setpoint: non-finite value")]
