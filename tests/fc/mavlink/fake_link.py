"""A ground-station link without a socket, for the server's tests: messages queued in `inbox` are received, what the
server sends is kept in `sent` / `frames`."""

from fc.contracts.mav import mav

GCS_SYSID, GCS_COMPID = 255, 190


class FakeLink:
    def __init__(self, name="gcs", onboard=False, sysid=1):
        self.name = name
        self.onboard = onboard
        self.mav = mav.MAVLink(None, sysid, 1)
        self.client = mav.MAVLink(None, GCS_SYSID, GCS_COMPID)
        self.inbox = []
        self.sent = []
        self.frames = []
        self.signed_only = False
        self.drops = {}
        self.peer_is_loopback = True

    def fileno(self):
        return -1

    def recv(self):
        out, self.inbox = self.inbox, []
        return out

    def send(self, msg):
        self.sent.append(msg)

    def send_frames(self, frames):
        self.frames.extend(frames)

    def deliver(self, msg):
        """`msg` as the ground station sends it (packed and parsed, so it carries its sender)."""
        self.inbox.extend(self.client.parse_buffer(msg.pack(self.client)))

    def types(self):
        return [m.get_type() for m in self.sent]
