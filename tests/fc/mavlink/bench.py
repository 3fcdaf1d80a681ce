"""A FlightController with the in-process plant and a GcsServer on a real loopback UDP link, and a pymavlink client:
the server's tests drive it step by step (no sim process)."""

import math

from fc.config.tree import load_config
from fc.contracts.mav import mav
from fc.estimation.estimator import HomeOrigin
from fc.flight.controller import FlightController
from fc.links.udp import MavUdpLink
from fc.mavlink.server import GcsServer
from sim.app.harness import Gcs, free_port
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant

NAN = math.nan
ORIGIN = HomeOrigin()


def fc_dialect(m):
    """`m` as a ground station whose MAVLink library knows every message of the fc's dialect reads it (QGC's C
    library has PROTOCOL_VERSION): the client's pymavlink dialect (`all`) has no message 300 and gives UNKNOWN_300,
    which is decoded again, CRC checked, with fc.contracts.mav. Other messages (and None) come back as they are."""
    if m is None or not m.get_type().startswith("UNKNOWN_"):
        return m
    (decoded,) = mav.MAVLink(None).parse_buffer(bytes(m.get_msgbuf()))
    return decoded


class Bench:
    """FlightController (config `overrides`) + in-process plant + GcsServer on loopback, a pymavlink client."""

    def __init__(self, overrides=None):
        cfg = load_config(overrides=overrides)
        self.fc = FlightController(cfg)
        self.sim = InProcessSim(Plant(load_profile("paper")), control_hz=cfg.control_rate_hz)
        client_port = free_port(2)
        self.link = MavUdpLink("gcs", ("127.0.0.1", free_port(2)), ("127.0.0.1", client_port), 1)
        self.server = GcsServer(self.fc, [self.link], ORIGIN, 1)
        self.server.sim_link_ok = True
        self.gcs = Gcs(client_port)
        self.pump(1)
        self.gcs.wait("HEARTBEAT", timeout_s=5)

    def pump(self, steps=1):
        for _ in range(steps):
            st = self.sim.state()
            self.sim.advance(self.fc.step(st))
            self.server.poll()
            self.server.tick(st)

    def request(self, send, reply_type, cond=lambda _m: True, steps=50, drain=True):
        if drain:
            self.gcs.drain()
        send()
        for _ in range(steps):
            self.pump(1)
            m = self.gcs.recv(0.02)
            while m is not None:
                if m.get_type() == reply_type and cond(m):
                    return m
                m = self.gcs.recv(0.0)
        raise AssertionError(f"no {reply_type}")

    def command(self, cmd, *params, target=(1, 1)):
        p = list(params) + [0.0] * (7 - len(params))
        return self.request(lambda: self.gcs.mav.command_long_send(target[0], target[1], cmd, 0, *p),
                            "COMMAND_ACK", lambda m: m.command == cmd)

    def command_int(self, cmd, frame, x, y, z, p4=NAN):
        return self.request(lambda: self.gcs.mav.command_int_send(1, 1, frame, cmd, 0, 0, 0, 0, 0, p4, x, y, z),
                            "COMMAND_ACK", lambda m: m.command == cmd)

    def upload(self, items):
        """Upload a mission over MAVLink, `items` as MISSION_ITEM_INT field tuples after seq (frame, command,
        param1-4, x, y, z); the MISSION_ACK type."""
        self.gcs.drain()
        self.gcs.mav.mission_count_send(1, 1, len(items), 0)
        for _ in range(200):
            self.pump(1)
            m = self.gcs.recv(0.02)
            if m is None:
                continue
            if m.get_type() == "MISSION_REQUEST_INT":
                frame, cmd, p1, p2, p3, p4, x, y, z = items[m.seq]
                self.gcs.mav.mission_item_int_send(1, 1, m.seq, frame, cmd, 0, 1, p1, p2, p3, p4, x, y, z, 0)
            elif m.get_type() == "MISSION_ACK":
                return m.type
        raise AssertionError("no MISSION_ACK")

    def snapshot(self):
        fc = self.fc
        return (fc.mode, fc.armed, fc.hold_ned_m, fc.takeoff_alt_m, fc.mission.version, fc.offboard.setpoint,
                fc.follow.external, fc.failsafe)

    def close(self):
        self.gcs.close()
        self.link.close()
