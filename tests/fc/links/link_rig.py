"""A FlightController and its GcsServer on two real loopback UDP links (gcs, api), raw pymavlink clients beside them.

No sim process: the server is pumped by hand (`pump`), waiting on the sockets with a deadline, never sleeping.
"""

import select
import socket
import time

from fc.config.tree import load_config
from fc.contracts.mav import mav
from fc.contracts.signing import install, timestamp_ticks
from fc.estimation.estimator import HomeOrigin
from fc.flight.controller import FlightController
from fc.links.signing_keys import KeyStore
from fc.links.udp import MavUdpLink
from fc.mavlink.server import GcsServer

KEY = bytes(range(1, 33))
OTHER_KEY = bytes(range(101, 133))
REQUEST_MESSAGE, ARM = mav.MAV_CMD_REQUEST_MESSAGE, mav.MAV_CMD_COMPONENT_ARM_DISARM
AUTOPILOT_VERSION = 148


class Client:
    """A raw UDP MAVLink 2 client on its own loopback port."""

    def __init__(self, to_port, sysid=255, compid=190, key=None, timestamp=None, link_id=0):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.to = ("127.0.0.1", to_port)
        self.mav = mav.MAVLink(None, sysid, compid)
        self.mav.robust_parsing = True
        if key is not None:
            install(self.mav, key, timestamp_ticks(time.time()) if timestamp is None else timestamp, link_id)
        self.seen = []

    def frame(self, msg, v1=False):
        buf = msg.pack(self.mav, force_mavlink1=v1)
        self.mav.seq = (self.mav.seq + 1) & 0xFF
        return buf

    def send(self, msg, v1=False):
        self.send_raw(self.frame(msg, v1))

    def send_raw(self, data):
        self.sock.sendto(data, self.to)

    def command(self, cmd, *params, target=(1, 1), v1=False):
        p = list(params) + [0.0] * (7 - len(params))
        self.send(mav.MAVLink_command_long_message(target[0], target[1], cmd, 0, *p), v1=v1)

    def read(self):
        """Everything that arrived (kept in `seen`)."""
        out = []
        while True:
            try:
                data = self.sock.recv(65536)
            except BlockingIOError:
                break
            out.extend(m for m in self.mav.parse_buffer(data) or [] if m.get_type() != "BAD_DATA")
        self.seen.extend(out)
        return out

    def close(self):
        self.sock.close()


class Rig:
    """fc + server over a gcs and an api MavUdpLink; `keys` is the key store (a key file in `tmp`)."""

    def __init__(self, tmp, key=None, gcs_policy="auto", api_policy="off", **link_kw):
        self.fc = FlightController(load_config())
        self.remote = {"gcs": free_port(), "api": free_port()}
        self.gcs_link = MavUdpLink("gcs", ("127.0.0.1", 0), ("127.0.0.1", self.remote["gcs"]), 1,
                                   peer_sysid=lambda: int(self.fc.cfg.link.gcs_sysid), **link_kw)
        self.api_link = MavUdpLink("api", ("127.0.0.1", 0), ("127.0.0.1", self.remote["api"]), 1, onboard=True,
                                   peer_sysid=lambda: int(self.fc.cfg.link.api_sysid), **link_kw)
        self.key_path = tmp / "signing.key"
        self.keys = KeyStore(self.key_path, [(self.gcs_link, gcs_policy), (self.api_link, api_policy)])
        if key is not None:
            self.keys.set_key(key, 0)
        self.keys.load()
        self.server = GcsServer(self.fc, [self.gcs_link, self.api_link], HomeOrigin(), 1, signing=self.keys)
        self.clients = []

    def port(self, link="gcs"):
        return (self.gcs_link if link == "gcs" else self.api_link).sock.getsockname()[1]

    def client(self, link="gcs", **kw):
        c = Client(self.port(link), **kw)
        self.clients.append(c)
        return c

    def pump(self, wait_s=1.0):
        """Wait (up to `wait_s`) for a datagram on a link, then poll and tick the server once."""
        select.select([self.gcs_link.sock, self.api_link.sock], [], [], wait_s)
        self.server.poll()
        self.server.tick(None)

    def wait_for(self, client, pred, timeout_s=3.0, link_wait_s=0.05):
        """Pump until `client` received a message matching `pred`; that message (AssertionError at the deadline)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.pump(link_wait_s)
            select.select([client.sock], [], [], 0.01)
            for m in client.read():
                if pred(m):
                    return m
        raise AssertionError("no matching message")

    def until(self, cond, timeout_s=3.0):
        """Pump until `cond()` holds (AssertionError at the deadline)."""
        deadline = time.monotonic() + timeout_s
        while not cond():
            assert time.monotonic() < deadline, "condition not met"
            self.pump(0.05)

    def ack(self, client, cmd, timeout_s=3.0):
        return self.wait_for(client, lambda m: m.get_type() == "COMMAND_ACK" and m.command == cmd, timeout_s)

    def close(self):
        for c in self.clients:
            c.close()
        self.gcs_link.close()
        self.api_link.close()


def free_port():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def acks(client, cmd):
    return [m for m in client.seen if m.get_type() == "COMMAND_ACK" and m.command == cmd]
