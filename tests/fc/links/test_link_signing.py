"""MAVLink 2 signing on the fc's links over real loopback sockets: signed-only refusals, the timestamp lock-out,
SETUP_SIGNING's rules, the key file."""

import os
import stat
import time

import pytest
from link_rig import ARM, AUTOPILOT_VERSION, KEY, OTHER_KEY, REQUEST_MESSAGE, Client, Rig, acks

from fc.contracts.link_drops import Drop
from fc.contracts.mav import mav
from fc.contracts.signing import (
    KEY_FILE_BYTES,
    RESTART_MARGIN_TICKS,
    decode_key_file,
    restart_timestamp,
    timestamp_ticks,
)
from fc.links.signing_keys import KeyStore, read_key_file


@pytest.fixture
def rig(tmp_path):
    r = Rig(tmp_path, key=KEY)
    yield r
    r.close()


def now_ticks():
    return timestamp_ticks(time.time())


def test_a_keyed_gcs_link_is_signed_only_and_answers_signed(rig):
    assert rig.gcs_link.signed_only and not rig.api_link.signed_only
    gcs = rig.client(key=KEY)
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
    ack = rig.ack(gcs, REQUEST_MESSAGE)
    assert ack.result == mav.MAV_RESULT_ACCEPTED and ack._signed


@pytest.mark.parametrize(("kind", "drop"), [
    ("unsigned", Drop.UNSIGNED), ("wrong_key", Drop.BAD_SIGNATURE), ("replay", Drop.REPLAY),
    ("mavlink1", Drop.MAVLINK1), ("stale", Drop.STALE),
])
def test_the_signed_only_link_refuses_and_counts(rig, kind, drop):
    gcs = rig.client(key=KEY)
    arm = mav.MAVLink_command_long_message(1, 1, ARM, 0, 1, 0, 0, 0, 0, 0, 0)
    if kind == "unsigned":
        rig.client().send(arm)
    elif kind == "wrong_key":
        rig.client(key=OTHER_KEY).send(arm)
    elif kind == "replay":
        frame = gcs.frame(mav.MAVLink_command_long_message(1, 1, REQUEST_MESSAGE, 0, AUTOPILOT_VERSION,
                                                           0, 0, 0, 0, 0, 0))
        gcs.send_raw(frame)
        rig.ack(gcs, REQUEST_MESSAGE)
        gcs.send_raw(frame)
    elif kind == "mavlink1":
        rig.client().send(arm, v1=True)
    else:
        rig.client(key=KEY, compid=191, timestamp=now_ticks() - 3 * 60 * 100_000).send(arm)
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION, 1)
    rig.ack(gcs, REQUEST_MESSAGE)  # processed after the refused frame: the link still answers the real GCS
    assert rig.gcs_link.drops[drop] == 1
    assert not rig.fc.armed and not acks(gcs, ARM)
    assert len(acks(gcs, REQUEST_MESSAGE)) == (2 if kind == "replay" else 1)


def test_an_unsigned_heartbeat_passes_for_discovery_marked_unsigned_and_does_not_pin(rig):
    c = rig.client()
    c.send(mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
    import select

    select.select([rig.gcs_link.sock], [], [], 2.0)
    got = rig.gcs_link.recv()
    assert [m.get_type() for m in got] == ["HEARTBEAT"] and got[0]._signed is False
    assert not rig.gcs_link.peer_learned


def test_a_forged_future_timestamp_does_not_lock_the_gcs_out(rig):
    gcs = rig.client(key=KEY)
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
    rig.ack(gcs, REQUEST_MESSAGE)
    # the attacker forges the GCS's stream (link 0, 255, 190) with a timestamp far ahead, signed with another key
    forger = rig.client(key=OTHER_KEY, timestamp=now_ticks() + 10**9)
    forger.command(ARM, 1.0)
    for i in range(5):
        gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION, i)
        assert rig.ack(gcs, REQUEST_MESSAGE).result == mav.MAV_RESULT_ACCEPTED
    assert rig.gcs_link.drops[Drop.BAD_SIGNATURE] == 1 and not rig.fc.armed


def test_pymavlinks_own_check_is_locked_out_by_the_same_forgery():
    """Why the fixed check exists: the library records the timestamp before it checks the tag."""
    rx = mav.MAVLink(None, 1, 1)
    rx.robust_parsing = True
    rx.signing.secret_key, rx.signing.timestamp = KEY, now_ticks()
    legit = Client(9, key=KEY)
    forger = Client(9, key=OTHER_KEY, timestamp=now_ticks() + 10**9)
    hb = mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, 0, 0, 0, 0, 3)
    assert rx.parse_buffer(legit.frame(hb))[0].get_type() == "HEARTBEAT"
    rx.parse_buffer(forger.frame(hb))
    assert rx.parse_buffer(legit.frame(hb))[0].get_type() == "BAD_DATA"
    legit.close()
    forger.close()


def test_setup_signing_sets_the_first_key_unsigned_then_needs_it(tmp_path):
    rig = Rig(tmp_path, gcs_policy="off")  # unsigned frames reach the service, which must refuse a change
    try:
        assert rig.keys.key is None
        c = rig.client()
        c.send(mav.MAVLink_setup_signing_message(1, 1, list(KEY), now_ticks()))
        rig.wait_for(c, lambda m: m.get_type() == "STATUSTEXT" and m.text == "Signing key set")
        assert rig.keys.key == KEY and read_key_file(rig.key_path)[0] == KEY
        c.send(mav.MAVLink_setup_signing_message(1, 1, list(OTHER_KEY), now_ticks()))  # unsigned change
        c.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
        rig.ack(c, REQUEST_MESSAGE)
        assert rig.keys.key == KEY
        assert rig.server.rejected == {"SETUP_SIGNING: a change needs the current key": 1}
        signer = rig.client(key=KEY)
        signer.send(mav.MAVLink_setup_signing_message(1, 1, [0] * 32, 0))  # disable, signed with the key
        rig.wait_for(signer, lambda m: m.get_type() == "STATUSTEXT" and m.text == "Signing disabled")
        assert rig.keys.key is None and not rig.key_path.exists()
    finally:
        rig.close()


def test_setup_signing_on_a_signed_only_link_must_be_signed(rig):
    c = rig.client()
    c.send(mav.MAVLink_setup_signing_message(1, 1, list(OTHER_KEY), now_ticks()))
    gcs = rig.client(key=KEY)
    gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
    rig.ack(gcs, REQUEST_MESSAGE)
    assert rig.keys.key == KEY and rig.gcs_link.drops[Drop.UNSIGNED] == 1
    gcs.send(mav.MAVLink_setup_signing_message(1, 1, list(OTHER_KEY), now_ticks()))
    rig.until(lambda: rig.keys.key == OTHER_KEY)  # (its NOTICE is signed with the new key)
    assert read_key_file(rig.key_path)[0] == OTHER_KEY


def test_setup_signing_is_refused_on_a_link_not_configured_for_it(tmp_path):
    rig = Rig(tmp_path)
    try:
        api = rig.client("api", sysid=245)
        api.send(mav.MAVLink_setup_signing_message(1, 1, list(KEY), now_ticks()))
        api.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
        rig.ack(api, REQUEST_MESSAGE)
        assert rig.keys.key is None and not rig.key_path.exists()
        assert rig.server.rejected == {"SETUP_SIGNING: not the provisioning link": 1}
    finally:
        rig.close()


def test_setup_signing_is_refused_while_armed(tmp_path):
    from sim.plant.inprocess import InProcessSim
    from sim.plant.params import load_profile
    from sim.plant.plant import Plant

    rig = Rig(tmp_path, key=KEY)
    try:
        sim = InProcessSim(Plant(load_profile("paper")), control_hz=rig.fc.cfg.control_rate_hz)
        rig.server.sim_link_ok = True

        def step(n):
            for _ in range(n):
                st = sim.state()
                sim.advance(rig.fc.step(st))
                rig.server.poll()
                rig.server.tick(st)

        step(600)  # the land detector confirms the ground
        gcs = rig.client(key=KEY)
        gcs.command(ARM, 1.0)
        for _ in range(200):
            step(1)
            gcs.read()
            if acks(gcs, ARM):
                break
        assert acks(gcs, ARM)[0].result == mav.MAV_RESULT_ACCEPTED and rig.fc.armed
        gcs.send(mav.MAVLink_setup_signing_message(1, 1, list(OTHER_KEY), now_ticks()))
        gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
        for _ in range(200):
            step(1)
            gcs.read()
            if acks(gcs, REQUEST_MESSAGE):
                break
        assert acks(gcs, REQUEST_MESSAGE)
        assert rig.keys.key == KEY and read_key_file(rig.key_path)[0] == KEY
        assert rig.server.rejected == {"SETUP_SIGNING: armed": 1}
    finally:
        rig.close()


def test_the_key_file_is_private_and_survives_a_restart(tmp_path):
    rig = Rig(tmp_path, key=KEY)
    try:
        data = rig.key_path.read_bytes()
        assert len(data) == KEY_FILE_BYTES and stat.S_IMODE(os.stat(rig.key_path).st_mode) == 0o600
        gcs = rig.client(key=KEY)
        gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
        rig.ack(gcs, REQUEST_MESSAGE)
        rig.keys.save()
        _, stored = decode_key_file(rig.key_path.read_bytes())
        assert stored >= gcs.mav.signing.timestamp - 1  # the latest timestamp seen is kept
    finally:
        rig.close()
    again = Rig(tmp_path)  # a restart: the key comes back from the file
    try:
        assert again.keys.key == KEY and again.gcs_link.signed_only
        assert again.gcs_link.mav.signing.timestamp > stored
        gcs = again.client(key=KEY)
        gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)
        assert again.ack(gcs, REQUEST_MESSAGE).result == mav.MAV_RESULT_ACCEPTED
    finally:
        again.close()


def test_a_bad_key_file_is_a_one_line_error(tmp_path, capsys):
    from fc.__main__ import main

    bad = tmp_path / "bad.key"
    bad.write_bytes(b"short")
    assert main(["--signing-key", str(bad), "--tlog", str(tmp_path / "fc.tlog")]) == 2  # before any bind
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "signing key file has 32 or 40 bytes" in err[0]


def test_an_unsigned_api_link_of_a_signing_fc_must_stay_on_loopback(tmp_path, capsys):
    from fc.__main__ import main

    assert main(["--signing-key", str(tmp_path / "k"), "--api-host", "0.0.0.0", "--tlog",
                 str(tmp_path / "fc.tlog")]) == 2
    assert "must stay on 127.0.0.1" in capsys.readouterr().err


def test_the_restart_timestamp_is_past_the_stored_one_and_near_the_wall_clock():
    now = 10**12
    assert now < restart_timestamp(now - 5, now) <= now + 3 * 100_000  # a fresh GCS is not stale after a restart
    ahead = now + 10 * 60 * 100_000  # stored ahead of the wall clock: ArduPilot's minute on top
    assert restart_timestamp(ahead, now) == ahead + RESTART_MARGIN_TICKS


def test_the_timestamp_is_saved_at_once_when_pulled_ahead_of_the_wall_clock(tmp_path):
    wall = [1.7e9]
    rig = Rig(tmp_path, key=KEY)
    try:
        rig.keys.clock = lambda: wall[0]
        rig.keys.save()
        rig.gcs_link.mav.signing.timestamp = timestamp_ticks(wall[0]) + 10**8  # a signed sender far ahead
        wall[0] += 1.0
        rig.keys.tick()
        assert decode_key_file(rig.key_path.read_bytes())[1] >= timestamp_ticks(wall[0] - 1.0) + 10**8
    finally:
        rig.close()


def test_key_store_without_a_file_cannot_store():
    assert not KeyStore(None, []).can_store
