"""The GCS-loss watch: only the configured ground station's heartbeats count, and it runs from arming."""

import pytest
from fake_link import FakeLink

from fc.config.tree import load_config
from fc.contracts.mav import mav
from fc.contracts.modes import Mode
from fc.estimation.estimator import HomeOrigin
from fc.flight.controller import FlightController
from fc.flight.failsafe import FailsafeReason
from fc.mavlink.server import GcsServer

KEY = bytes(range(32))


def heartbeat(mav_type=mav.MAV_TYPE_GCS):
    return mav.MAVLink_heartbeat_message(mav_type, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)


@pytest.fixture
def rig():
    gcs, api = FakeLink("gcs"), FakeLink("api", onboard=True)
    fc = FlightController(load_config())
    server = GcsServer(fc, [gcs, api], HomeOrigin(), 1)
    server.sim_link_ok = True
    return server, gcs, api


def armed(server, now_s=0.0):
    """The vehicle armed (in the air as far as the failsafe knows: not confirmed landed), seen by the watch."""
    server.fc.armed = True
    server.gcs_watch.check(now_s)
    return server.gcs_watch


def deliver(server, link, msg, now_s, **kw):
    link.deliver(msg, **kw)
    for m in link.recv():
        server.router.route(server.links[[ls.link for ls in server.links].index(link)], m, now_s)


def test_armed_with_no_heartbeat_ever_the_link_is_lost_after_com_dl_loss_t(rig):
    server, _, _ = rig
    loss_s = server.fc.cfg.failsafe.gcs_loss_s
    watch = armed(server, 100.0)
    watch.check(100.0 + loss_s - 0.01)
    assert not watch.lost
    watch.check(100.0 + loss_s + 0.01)
    assert watch.lost and server.fc.failsafe is FailsafeReason.GCS_LINK_LOST and server.fc.mode is Mode.HOLD
    assert "GCS link lost: AUTO.LOITER" in [t for _, t in server.fc.events]


def test_disarmed_the_watch_never_fires(rig):
    server, _, _ = rig
    server.gcs_watch.check(0.0)
    server.gcs_watch.check(1e9)
    assert not server.gcs_watch.lost and server.fc.failsafe is None


def test_spoofed_heartbeats_from_other_systems_do_not_delay_the_loss(rig):
    server, gcs, api = rig
    loss_s = server.fc.cfg.failsafe.gcs_loss_s
    watch = armed(server, 0.0)
    deliver(server, gcs, heartbeat(), 1.0)  # the real ground station, once
    assert watch.heartbeat_wall_s == 1.0
    for k in range(2, 30):  # then only spoofs: other sysids, a vehicle's type, the API sysid on the GCS link
        t = float(k)
        deliver(server, gcs, heartbeat(), t, sysid=254)
        deliver(server, gcs, heartbeat(), t, sysid=245)
        deliver(server, gcs, heartbeat(mav.MAV_TYPE_QUADROTOR), t)
        deliver(server, api, heartbeat(), t, sysid=1)
        watch.check(t)
        assert watch.lost == (t - 1.0 > loss_s)
    assert watch.heartbeat_wall_s == 1.0 and watch.untrusted == 4 * 28


def test_the_api_client_counts_on_the_api_link(rig):
    server, _, api = rig
    watch = armed(server, 0.0)
    deliver(server, api, heartbeat(), 3.0, sysid=245)
    assert watch.heartbeat_wall_s == 3.0
    deliver(server, api, heartbeat(), 4.0)  # the configured ground station counts on any link
    assert watch.heartbeat_wall_s == 4.0


def test_the_configured_sysid_is_a_parameter(rig):
    server, gcs, _ = rig
    server.fc.reconfigure(server.params.set("MAV_GCS_SYSID", 200))
    deliver(server, gcs, heartbeat(), 2.0)
    assert server.gcs_watch.heartbeat_wall_s is None
    deliver(server, gcs, heartbeat(), 3.0, sysid=200)
    assert server.gcs_watch.heartbeat_wall_s == 3.0


def test_on_a_signed_only_link_only_a_signed_heartbeat_counts():
    gcs = FakeLink("gcs", signed_only=True)
    fc = FlightController(load_config())
    server = GcsServer(fc, [gcs], HomeOrigin(), 1)
    deliver(server, gcs, heartbeat(), 1.0)
    assert server.gcs_watch.heartbeat_wall_s is None and server.gcs_watch.untrusted == 1
    deliver(server, gcs, heartbeat(), 2.0, key=KEY)
    assert server.gcs_watch.heartbeat_wall_s == 2.0


def test_loss_is_told_once_a_heartbeat_regains_it_and_a_disarm_starts_afresh(rig):
    server, gcs, _ = rig
    loss_s = server.fc.cfg.failsafe.gcs_loss_s
    watch = armed(server, 0.0)
    watch.check(loss_s + 1.0)
    watch.check(loss_s + 2.0)
    assert [t for _, t in server.fc.events].count("GCS link lost: AUTO.LOITER") == 1
    deliver(server, gcs, heartbeat(), loss_s + 3.0)
    assert not watch.lost and server.fc.failsafe is None
    server.fc.disarm("test")
    watch.check(1000.0)
    assert watch.armed_wall_s is None
    armed(server, 2000.0)
    watch.check(2000.0 + loss_s + 0.5)
    assert watch.lost and server.fc.failsafe is FailsafeReason.GCS_LINK_LOST


def test_armed_silent_on_the_ground_the_loss_comes_at_takeoff(rig):
    server, _, _ = rig
    loss_s = server.fc.cfg.failsafe.gcs_loss_s
    server.fc.detector.landed = True  # armed, idling on the ground
    watch = armed(server, 0.0)
    watch.check(loss_s + 1.0)
    assert not watch.lost and server.fc.failsafe is None  # on the ground a GCS loss does nothing
    server.fc.detector.landed = False  # took off, still silent
    watch.check(loss_s + 2.0)
    assert watch.lost and server.fc.failsafe is FailsafeReason.GCS_LINK_LOST
