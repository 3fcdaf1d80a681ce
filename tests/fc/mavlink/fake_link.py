"""A ground-station link without a socket, for the server's tests: messages queued in `inbox` are received, what the
server sends is kept in `sent` / `frames`."""

from fc.contracts.mav import mav

GCS_SYSID, GCS_COMPID = 255, 190


class FakeLink:
    def __init__(self, name="gcs", onboard=False, sysid=1, signed_only=False):
        self.name = name
        self.onboard = onboard
        self.signed_only = signed_only
        self.mav = mav.MAVLink(None, sysid, 1)
        self.client = mav.MAVLink(None, GCS_SYSID, GCS_COMPID)
        self.inbox = []
        self.sent = []
        self.frames = []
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

    def deliver(self, msg, sysid=GCS_SYSID, compid=GCS_COMPID, key=None):
        """`msg` as a ground station sends it (packed and parsed, so it carries its sender): by default the
        configured one (255/190); with `key` signed with it and parsed by a receiver holding that key."""
        if sysid == GCS_SYSID and compid == GCS_COMPID and key is None:
            sender = self.client
        else:
            sender = mav.MAVLink(None, sysid, compid)
        receiver = sender
        if key is not None:
            sender.signing.secret_key = key
            sender.signing.sign_outgoing = True
            sender.signing.link_id = 1
            receiver = mav.MAVLink(None, sysid, compid)
            receiver.signing.secret_key = key
        self.inbox.extend(receiver.parse_buffer(msg.pack(sender)))

    def types(self):
        return [m.get_type() for m in self.sent]
