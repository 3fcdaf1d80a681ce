"""The ground-station server's tables: every handled message, stream and link command has its entry."""

import pytest
from fake_link import FakeLink

from fc.config.tree import load_config
from fc.contracts.mav import mav
from fc.estimation.estimator import HomeOrigin
from fc.flight.controller import FlightController
from fc.mavlink import builders, telemetry
from fc.mavlink.routing import HANDLED
from fc.mavlink.server import GcsServer


@pytest.fixture
def server():
    return GcsServer(FlightController(load_config()), [FakeLink(), FakeLink("api", onboard=True)], HomeOrigin(), 1)


def dialect_names():
    return {cls.msgname for cls in mav.mavlink_map.values()}


def test_every_handled_message_has_its_route_and_is_a_dialect_message(server):
    assert set(server.router.table) == HANDLED
    assert HANDLED <= dialect_names()


def test_every_stream_and_requestable_message_has_its_builder():
    assert set(telemetry.DEFAULT_RATES) | set(telemetry.ON_REQUEST) == set(builders.BUILDERS)
    assert telemetry.STATE_FREE <= set(telemetry.DEFAULT_RATES)
    assert set(builders.BUILDERS) <= dialect_names()
    assert set(telemetry.INDEXED) <= dialect_names() and not set(telemetry.INDEXED) & set(builders.BUILDERS)


def test_every_fast_stream_has_its_values_and_packs_its_own_message():
    # the byte equality of each fast frame with pymavlink's packing: test_hil_codec's fast-stream test
    assert set(builders.FAST_STREAMS) == set(builders.VALUES)
    assert set(builders.VALUES) <= set(telemetry.DEFAULT_RATES)
    for name, fast in builders.FAST_STREAMS.items():
        assert mav.mavlink_map[fast.msgid].msgname == name


def test_every_link_gets_every_stream_at_its_kind_rate(server):
    gcs, api = server.links
    for ls in server.links:
        assert set(ls.streams) == set(telemetry.DEFAULT_RATES)
        for name, s in ls.streams.items():
            assert (s.fast is not None) == (s.values is not None) == (name in builders.VALUES)
    for name, (normal, onboard) in telemetry.DEFAULT_RATES.items():  # rate 0: off until asked for
        assert gcs.streams[name].interval_s == pytest.approx(1.0 / normal if normal else 0.0)
        assert api.streams[name].interval_s == pytest.approx(1.0 / onboard if onboard else 0.0)


def test_link_commands_are_the_stream_commands(server):
    assert set(server.command_service.link_commands) == {
        mav.MAV_CMD_REQUEST_MESSAGE, mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
        mav.MAV_CMD_GET_HOME_POSITION, mav.MAV_CMD_REQUEST_PROTOCOL_VERSION}


def test_an_unrouted_message_is_counted_and_unanswered(server):
    gcs = server.links[0].link
    gcs.inbox.append(mav.MAVLink_request_data_stream_message(1, 1, 0, 4, 1))
    server.poll()
    assert server.ignored == {"REQUEST_DATA_STREAM": 1} and gcs.sent == []
