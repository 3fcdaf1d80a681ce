"""The example Zenoh configs of examples/zenoh (usrpwd + ACL, mutual TLS + ACL) on loopback with real sessions.

The gcs listens with its example file, the fc and sim connect with theirs (endpoints moved to a free port).
A refused peer gets no session: in peer mode zenoh.open returns but the gcs never lists it as a peer and no
sample reaches it; in client mode zenoh.open raises. A dropped put is checked against an allowed fence key
published after it, and against the same puts without the ACL, which arrive. Nothing sleeps.
"""

import json
import shutil
import subprocess
import time
from pathlib import Path

import pytest
import zenoh

from fc.__main__ import build_parser as fc_parser
from fc.__main__ import world_config
from fc.contracts.types import Obstacle, WorldSnapshot
from fc.contracts.world_codec import obstacles_key, target_key
from fc.contracts.zenoh_config import (
    KEEP_ALIVE,
    LEASE_MS,
    RX_MAX_MESSAGE_BYTES,
    hardening_gaps,
    session_config,
    session_settings,
)
from fc.links.world_link import WorldLink
from gcs.links.world_publisher import WorldPublisher
from sim.app.harness import free_port

REPO = Path(__file__).resolve().parents[3]
EXAMPLES = REPO / "examples" / "zenoh"
TIMEOUT_S = 10.0
NOW = 1000.0  # the fc's clock: fixed, so nothing goes stale while we wait
FENCE_SAMPLES = 20
REFEREE = "quadsitl/v1/sim/referee"
FC_CMD = "quadsitl/v1/fc/cmd"


def until(cond, *, each=None, timeout_s=TIMEOUT_S, what="the condition"):
    """Call `each()` until `cond()` holds; fail after timeout_s of wall time."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if each is not None:
            each()
        if cond():
            return
    raise AssertionError(f"{what} did not hold within {timeout_s} s")


def example(kind, who):
    return EXAMPLES / kind / f"{who}.json5"


def open_gcs(kind, endpoint):
    """The gcs's session: its example config, listening on `endpoint`."""
    return zenoh.open(session_config(zenoh, session_settings(None, listen=[endpoint],
                                                             config_file=example(kind, "gcs"))))


def peer_config(kind, who, endpoint, **inserts):
    """A connecting session's config: the example `who`.json5, connecting to `endpoint`, then `inserts`."""
    conf = session_config(zenoh, session_settings(None, connect=[endpoint], config_file=example(kind, who)))
    for key, value in inserts.items():
        conf.insert_json5(key.replace("__", "/"), json.dumps(value))
    return conf


def open_fc(kind, endpoint):
    """The fc's session exactly as `python -m fc --world --zenoh-config FILE --zenoh-connect EP` builds it."""
    args = fc_parser().parse_args(["--world", "--zenoh-config", str(example(kind, "fc")), "--zenoh-connect", endpoint])
    return zenoh.open(world_config(args))


def world(k):
    return WorldSnapshot(k / 50.0, Obstacle("target", (10.0, 0.0, -5.0), (1.0, 0.0, 0.0)),
                         (Obstacle("pillar", (20.0, 1.5, -5.0), (0.0, 0.0, 0.0), 1.5),))


class Stream:
    """The gcs's WorldPublisher and the fc's WorldLink; `step()` publishes one mission step and drains."""

    def __init__(self, gcs, fc):
        self.pub, self.link, self.k = WorldPublisher(gcs, 1), WorldLink(fc, 1), 0

    def step(self):
        self.pub.publish(world(self.k))
        self.k += 1
        self.link.drain(NOW)

    def delivered(self, n=3):
        rx = self.link.received
        return self.link.gcs_alive and rx["target"] >= n and rx["obstacles"] >= n

    def close(self):
        self.link.close()
        self.pub.close()


def fenced_counts(pub_session, sub_session, keys, fence):
    """Per key of `keys`, how many puts from `pub_session` reached `sub_session`, fenced by `fence`.

    The subscribers of `keys` are declared before the fence's, and every round puts each key and then the
    fence on the same link, so once FENCE_SAMPLES fence samples have arrived a put that passed would have too.
    """
    subs = {k: sub_session.declare_subscriber(k, zenoh.handlers.RingChannel(1000)) for k in keys}
    fence_sub = sub_session.declare_subscriber(fence, zenoh.handlers.RingChannel(1000))
    pubs = {k: pub_session.declare_publisher(k) for k in keys}
    fence_pub = pub_session.declare_publisher(fence)
    counts = dict.fromkeys(keys, 0)
    fenced = 0

    def round_():
        nonlocal fenced
        for k in keys:
            pubs[k].put(b'{"forbidden": true}')
        fence_pub.put(b'{"fence": true}')
        for k, s in subs.items():
            while s.try_recv() is not None:
                counts[k] += 1
        while fence_sub.try_recv() is not None:
            fenced += 1

    try:
        until(lambda: fenced >= FENCE_SAMPLES, each=round_, what=f"{FENCE_SAMPLES} fence samples on {fence}")
        for k, s in subs.items():  # what arrived with the last fence
            while s.try_recv() is not None:
                counts[k] += 1
    finally:
        for x in (*subs.values(), fence_sub, *pubs.values(), fence_pub):
            x.undeclare()
    return counts


@pytest.fixture
def tcp_endpoint():
    return f"tcp/127.0.0.1:{free_port()}"


@pytest.fixture
def in_repo(monkeypatch):
    """The example configs name their files relative to the repository root, where the README runs them."""
    monkeypatch.chdir(REPO)


@pytest.fixture(scope="module")
def tls_root(tmp_path_factory):
    """A tree with examples/zenoh/tls/certs made by the example's make-certs.sh, plus a self-signed rogue (CN fc)."""
    if shutil.which("openssl") is None:
        pytest.skip("the openssl command line is not installed: cannot make the test certificates")
    root = tmp_path_factory.mktemp("tls")
    certs = root / "examples" / "zenoh" / "tls" / "certs"
    subprocess.run(["sh", str(EXAMPLES / "tls" / "make-certs.sh"), str(certs)], check=True, capture_output=True)
    subprocess.run(["openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256", "-nodes",
                    "-days", "2", "-subj", "/CN=fc", "-keyout", str(root / "rogue-key.pem"),
                    "-out", str(root / "rogue.pem")], check=True, capture_output=True)
    subprocess.run(["openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256", "-nodes",
                    "-days", "2", "-subj", "/CN=gcs", "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost",
                    "-keyout", str(root / "rogue-gcs-key.pem"), "-out", str(root / "rogue-gcs.pem")],
                   check=True, capture_output=True)
    return root


@pytest.fixture
def in_tls_root(tls_root, monkeypatch):
    monkeypatch.chdir(tls_root)
    return tls_root


@pytest.fixture
def tls_endpoint():
    return f"tls/127.0.0.1:{free_port()}"


# ---------------------------------------------------------------------------------------------- the files


@pytest.mark.parametrize("kind", ["usrpwd", "tls"])
@pytest.mark.parametrize("who", ["gcs", "fc", "sim"])
def test_example_configs_load_and_keep_the_hardened_defaults(kind, who):
    conf = zenoh.Config.from_file(str(example(kind, who)))

    def get(key):
        return json.loads(conf.get_json(key))

    assert hardening_gaps(conf.get_json) == []
    assert get("scouting/multicast/enabled") is False and get("scouting/gossip/enabled") is False
    assert get("transport/link/rx/max_message_size") == RX_MAX_MESSAGE_BYTES
    assert get("transport/link/tx/lease") == LEASE_MS and get("transport/link/tx/keep_alive") == KEEP_ALIVE
    proto = "tcp" if kind == "usrpwd" else "tls"
    if who == "gcs":
        assert get("listen/endpoints") == [f"{proto}/127.0.0.1:7447"] and get("connect/endpoints") == []
        acl = get("access_control")
        assert acl["enabled"] is True and acl["default_permission"] == "deny"
    else:
        assert get("connect/endpoints") == [f"{proto}/127.0.0.1:7447"] and get("listen/endpoints") == []
    if kind == "tls":
        assert get("transport/link/protocols") == ["tls"]
        assert get("transport/link/tls/enable_mtls") is True


def test_a_misspelt_key_in_a_config_file_is_an_error(tmp_path):
    bad = tmp_path / "bad.json5"
    bad.write_text('{ transport: { auth: { usrpwd: { usr: "fc" } } } }')
    with pytest.raises(zenoh.ZError):
        zenoh.Config.from_file(str(bad))


def test_the_default_config_has_every_hardening_gap_named():
    gaps = hardening_gaps(zenoh.Config().get_json)
    assert {"scouting/multicast/enabled", "scouting/gossip/enabled", "transport/link/rx/max_message_size",
            "transport/link/tx/lease"} <= {key for key, _ in gaps}


def test_a_config_file_is_warned_of_each_hardening_gap_by_name(tmp_path, caplog):
    f = tmp_path / "weak.json5"
    f.write_text('{ listen: { endpoints: ["tcp/0.0.0.0:7447"] }, scouting: { multicast: { enabled: false } },'
                 '  transport: { link: { tx: { lease: 10000 } } } }')
    conf = session_config(zenoh, session_settings(None, config_file=f))
    assert [key for key, _ in hardening_gaps(conf.get_json)] == [
        "scouting/gossip/enabled", "transport/link/rx/max_message_size", "transport/link/tx/lease",
        "listen/endpoints"]
    warned = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert len(warned) == 4 and all(str(f) in w for w in warned)
    assert any("every interface (tcp/0.0.0.0:7447)" in w for w in warned)
    assert not any("multicast" in w for w in warned)


@pytest.mark.parametrize("text", [None, '{ mode: "peer" ', '{ transport: { auth: { usrpwd: { usr: "fc" } } } }'],
                         ids=["missing", "not-json5", "unknown-key"])
def test_a_bad_config_file_is_one_line_naming_the_file(tmp_path, text):
    f = tmp_path / "z.json5"
    if text is not None:
        f.write_text(text)
    with pytest.raises(ValueError) as err:
        session_config(zenoh, session_settings(None, config_file=f))
    msg = str(err.value)
    assert msg.startswith(f"zenoh config {f}: ") and "\n" not in msg and ".rs:" not in msg


def test_a_config_naming_files_that_are_not_there_is_refused_before_any_link(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # neither users.txt nor the certificates are here
    for kind, who, named in (("usrpwd", "gcs", "users.txt"), ("tls", "fc", "fc-key.pem"), ("tls", "gcs", "ca.pem")):
        with pytest.raises(ValueError, match="no such file") as err:
            session_config(zenoh, session_settings(None, config_file=example(kind, who)))
        assert str(example(kind, who)) in str(err.value) and named in str(err.value)


# ---------------------------------------------------------------------------------------------- usrpwd + ACL


def test_usrpwd_fc_with_its_password_gets_the_world_through_world_link(in_repo, tcp_endpoint):
    with open_gcs("usrpwd", tcp_endpoint) as gcs, open_fc("usrpwd", tcp_endpoint) as fc:
        stream = Stream(gcs, fc)
        try:
            until(stream.delivered, each=stream.step, what="target, obstacles and liveliness at the fc")
            snap = stream.link.snapshot(NOW)
            assert snap is not None and snap.target is not None and snap.target.p_ned_m == (10.0, 0.0, -5.0)
            assert stream.link.buffer.counters()["not_json"] == 0
        finally:
            stream.close()


def test_usrpwd_sim_gets_the_obstacles_and_its_referee_reports_reach_the_gcs(in_repo, tcp_endpoint):
    with (open_gcs("usrpwd", tcp_endpoint) as gcs,
          zenoh.open(peer_config("usrpwd", "sim", tcp_endpoint)) as sim):
        assert fenced_counts(gcs, sim, [], obstacles_key(1)) == {}  # the fence itself is the delivery
        assert fenced_counts(sim, gcs, [], REFEREE) == {}


@pytest.mark.parametrize("credentials", [{"user": "fc", "password": "not-the-password"},
                                         {"user": "fc", "password": ""}, {"user": None, "password": None},
                                         {"user": "intruder", "password": "EXAMPLE-fc-password-change-me"}],
                         ids=["wrong-password", "empty-password", "no-credentials", "unknown-user"])
def test_usrpwd_bad_credentials_get_no_session_and_no_data(in_repo, tcp_endpoint, credentials):
    with open_gcs("usrpwd", tcp_endpoint) as gcs, open_fc("usrpwd", tcp_endpoint) as fc:
        # peer mode (the fc's): open returns after its scouting delay, having been refused meanwhile
        with zenoh.open(peer_config("usrpwd", "fc", tcp_endpoint, transport__auth__usrpwd=credentials)) as rogue:
            stream, rogue_link = Stream(gcs, fc), WorldLink(rogue, 1)
            try:
                until(lambda: stream.delivered(FENCE_SAMPLES), each=lambda: (stream.step(), rogue_link.drain(NOW)),
                      what="the world at the good fc")
                rogue_link.drain(NOW)
                assert rogue_link.received == dict.fromkeys(rogue_link.received, 0)
                assert not rogue_link.gcs_alive
                assert list(rogue.info.peers_zid()) == []
                assert [str(z) for z in gcs.info.peers_zid()] == [str(fc.info.zid())]
            finally:
                rogue_link.close()
                stream.close()
        # client mode: open itself fails
        with pytest.raises(zenoh.ZError):
            zenoh.open(peer_config("usrpwd", "fc", tcp_endpoint, mode="client", connect__timeout_ms=1000,
                                   transport__auth__usrpwd=credentials))


def test_usrpwd_acl_drops_the_fc_s_puts_it_may_only_read(in_repo, tcp_endpoint):
    """A forged target, obstacle set, referee report and fc command from the fc's login never reach the gcs.

    The fc may send no data at all, so the fence is the sim's referee stream (another link): it shows the
    gcs was receiving while the fc published.
    """
    with open_gcs("usrpwd", tcp_endpoint) as gcs, open_fc("usrpwd", tcp_endpoint) as fc:
        with zenoh.open(peer_config("usrpwd", "sim", tcp_endpoint)) as sim:
            fence = sim.declare_publisher(REFEREE)
            keys = [target_key(1), obstacles_key(1), FC_CMD, REFEREE]
            subs = {k: gcs.declare_subscriber(k, zenoh.handlers.RingChannel(1000)) for k in keys}
            pubs = {k: fc.declare_publisher(k) for k in keys}
            counts, fenced = dict.fromkeys(keys, 0), [0]

            def round_():
                for p in pubs.values():
                    p.put(b'{"forged": true}')
                fence.put(b'{"fence": true}')
                for k, s in subs.items():
                    while (x := s.try_recv()) is not None:
                        if x.payload.to_bytes() == b'{"fence": true}':
                            fenced[0] += 1
                        else:
                            counts[k] += 1

            until(lambda: fenced[0] >= FENCE_SAMPLES, each=round_, what="the sim's referee reports at the gcs")
            assert counts == dict.fromkeys(keys, 0)
            # how: the gcs's subscriptions are never declared to the fc, so the fc has no one to send them to
            assert not any(p.matching_status.matching for p in pubs.values())


def test_usrpwd_acl_drops_gcs_puts_outside_the_fc_s_world_keys(in_repo, tcp_endpoint):
    with open_gcs("usrpwd", tcp_endpoint) as gcs, open_fc("usrpwd", tcp_endpoint) as fc:
        forbidden = [target_key(2), obstacles_key(2), FC_CMD, REFEREE, "quadsitl/v1/world/extra"]
        assert fenced_counts(gcs, fc, forbidden, target_key(1)) == dict.fromkeys(forbidden, 0)


def test_without_the_acl_the_same_puts_do_arrive(tcp_endpoint):
    """The control of the two tests above: the hardened defaults alone (no ACL) let these puts through."""
    with (zenoh.open(session_config(zenoh, session_settings(listen=[tcp_endpoint]))) as gcs,
          zenoh.open(session_config(zenoh, session_settings(connect=[tcp_endpoint]))) as fc):
        forbidden = [target_key(2), FC_CMD, REFEREE]
        assert all(n > 0 for n in fenced_counts(gcs, fc, forbidden, target_key(1)).values())
        assert all(n > 0 for n in fenced_counts(fc, gcs, [target_key(1), REFEREE], obstacles_key(1)).values())


def test_usrpwd_sim_may_not_read_the_target(in_repo, tcp_endpoint):
    with (open_gcs("usrpwd", tcp_endpoint) as gcs,
          zenoh.open(peer_config("usrpwd", "sim", tcp_endpoint)) as sim):
        assert fenced_counts(gcs, sim, [target_key(1)], obstacles_key(1)) == {target_key(1): 0}


# ---------------------------------------------------------------------------------------------- mutual TLS + ACL


def test_tls_ca_signed_fc_gets_the_world_through_world_link(in_tls_root, tls_endpoint):
    with open_gcs("tls", tls_endpoint) as gcs, open_fc("tls", tls_endpoint) as fc:
        stream = Stream(gcs, fc)
        try:
            until(stream.delivered, each=stream.step, what="target, obstacles and liveliness at the fc")
            assert stream.link.snapshot(NOW) is not None
        finally:
            stream.close()


@pytest.mark.parametrize("rogue", ["self-signed", "no-certificate", "plain-tcp"])
def test_tls_a_client_the_ca_did_not_sign_gets_no_session_and_no_data(in_tls_root, tls_endpoint, rogue):
    if rogue == "self-signed":  # CN fc, the name the ACL allows, but not signed by the CA
        inserts = {"transport__link__tls__connect_certificate": str(in_tls_root / "rogue.pem"),
                   "transport__link__tls__connect_private_key": str(in_tls_root / "rogue-key.pem")}
    elif rogue == "no-certificate":
        inserts = {"transport__link__tls__enable_mtls": False}
    else:  # the same port without TLS
        inserts = {"transport__link__protocols": ["tcp"],
                   "connect__endpoints": [tls_endpoint.replace("tls/", "tcp/")]}
    with open_gcs("tls", tls_endpoint) as gcs, open_fc("tls", tls_endpoint) as fc:
        with zenoh.open(peer_config("tls", "fc", tls_endpoint, **inserts)) as bad:
            stream, bad_link = Stream(gcs, fc), WorldLink(bad, 1)
            try:
                until(lambda: stream.delivered(FENCE_SAMPLES), each=lambda: (stream.step(), bad_link.drain(NOW)),
                      what="the world at the good fc")
                bad_link.drain(NOW)
                assert bad_link.received == dict.fromkeys(bad_link.received, 0)
                assert list(bad.info.peers_zid()) == []
                assert [str(z) for z in gcs.info.peers_zid()] == [str(fc.info.zid())]
            finally:
                bad_link.close()
                stream.close()
        with pytest.raises(zenoh.ZError):
            zenoh.open(peer_config("tls", "fc", tls_endpoint, mode="client", connect__timeout_ms=1000, **inserts))


def test_tls_the_fc_refuses_a_rogue_gcs_whose_certificate_the_ca_did_not_sign(in_tls_root, tls_endpoint):
    """The certificate names the right address (IP 127.0.0.1) but is self-signed: the fc never opens a session."""
    conf = session_config(zenoh, session_settings(None, listen=[tls_endpoint], config_file=example("tls", "gcs")))
    conf.insert_json5("transport/link/tls/listen_certificate", json.dumps(str(in_tls_root / "rogue-gcs.pem")))
    conf.insert_json5("transport/link/tls/listen_private_key", json.dumps(str(in_tls_root / "rogue-gcs-key.pem")))
    with zenoh.open(conf) as rogue_gcs, open_fc("tls", tls_endpoint) as fc:
        stream = Stream(rogue_gcs, fc)
        try:
            for _ in range(FENCE_SAMPLES):  # the fc's open has already been refused at least once (see above)
                stream.step()
            assert stream.link.received == dict.fromkeys(stream.link.received, 0) and not stream.link.gcs_alive
            assert list(fc.info.peers_zid()) == [] and list(rogue_gcs.info.peers_zid()) == []
        finally:
            stream.close()


@pytest.mark.parametrize("dictionary", [None, "fc:a-guess\n"], ids=["no-usrpwd", "wrong-dictionary"])
def test_usrpwd_a_listener_that_does_not_know_the_fc_s_password_gets_no_session(in_repo, tmp_path, tcp_endpoint,
                                                                                 dictionary):
    """A stock zenoh impostor on the gcs's port: refused by the fc (no usrpwd) or refusing it (wrong password).

    This is the listener failing to check the fc, not the fc checking the listener: usrpwd gives the fc no
    credential of the gcs (examples/zenoh/README.md); mutual TLS does (the test above).
    """
    conf = session_config(zenoh, session_settings(listen=[tcp_endpoint]))
    if dictionary is not None:
        (tmp_path / "users.txt").write_text(dictionary)
        conf.insert_json5("transport/auth/usrpwd/dictionary_file", json.dumps(str(tmp_path / "users.txt")))
    with zenoh.open(conf) as impostor, open_fc("usrpwd", tcp_endpoint) as fc:
        stream = Stream(impostor, fc)
        try:
            for _ in range(FENCE_SAMPLES):  # the fc's open has already been refused at least once
                stream.step()
            assert stream.link.received == dict.fromkeys(stream.link.received, 0) and not stream.link.gcs_alive
            assert list(fc.info.peers_zid()) == [] and list(impostor.info.peers_zid()) == []
        finally:
            stream.close()


def test_tls_acl_matches_the_certificate_common_name(in_tls_root, tls_endpoint):
    """The sim's certificate (CN sim) gets the obstacles but not the target, and may report; the fc's may not."""
    with (open_gcs("tls", tls_endpoint) as gcs, open_fc("tls", tls_endpoint) as fc,
          zenoh.open(peer_config("tls", "sim", tls_endpoint)) as sim):
        assert fenced_counts(gcs, sim, [target_key(1)], obstacles_key(1)) == {target_key(1): 0}
        assert fenced_counts(gcs, fc, [FC_CMD, target_key(2)], target_key(1)) == {FC_CMD: 0, target_key(2): 0}
        assert fenced_counts(sim, gcs, [], REFEREE) == {}


def test_a_user_without_a_password_is_refused_by_the_config_itself():
    with pytest.raises(zenoh.ZError):
        zenoh.Config().insert_json5("transport/auth/usrpwd", json.dumps({"user": "fc", "password": None}))
