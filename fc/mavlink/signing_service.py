"""SETUP_SIGNING: a new (or no) signing key, under PX4's rules, on the provisioning link only. Pure.

Accepted only while disarmed, only on the link `link.signing_setup` names and only from a loopback peer; once a
key exists, a change or disable must be signed with it (PX4). It is never forwarded; a refusal is counted and
told once per reason, an accepted change is told as a NOTICE.
"""

from __future__ import annotations

import enum
from typing import Any, Protocol

from fc.contracts.mav import mav
from fc.contracts.signing import KEY_BYTES, is_zero_key
from fc.flight.controller import FlightController
from fc.mavlink.routing import Address, Handler, Rejections, Reply
from fc.mavlink.telemetry import LinkState


class SigningKeys(Protocol):
    """The key store the service drives (fc.links.signing_keys.KeyStore)."""

    key: bytes | None

    @property
    def can_store(self) -> bool: ...

    def set_key(self, key: bytes, timestamp: int) -> None: ...

    def disable(self) -> None: ...

    def tick(self) -> None: ...


class SetupRefusal(enum.Enum):
    """Why a SETUP_SIGNING addressed to us was refused."""

    NO_KEY_STORE = "no key file (fc --signing-key)"
    WRONG_LINK = "not the provisioning link"
    NOT_LOOPBACK = "not from 127.0.0.1"
    ARMED = "armed"
    UNSIGNED_CHANGE = "a change needs the current key"
    BAD_KEY = "bad key"


class SigningService:
    """SETUP_SIGNING over a key store."""

    def __init__(self, fc: FlightController, address: Address, keys: SigningKeys | None, reject: Rejections):
        self.fc = fc
        self.address = address
        self.keys = keys
        self._reject = reject

    def handlers(self) -> dict[str, Handler]:
        return {"SETUP_SIGNING": self.on_setup_signing}

    def refusal(self, ls: LinkState, msg: Any) -> SetupRefusal | None:
        """Why this SETUP_SIGNING may not be applied (None: it may)."""
        keys = self.keys
        if keys is None or not keys.can_store:
            return SetupRefusal.NO_KEY_STORE
        if ls.link.name != self.fc.cfg.link.signing_setup:
            return SetupRefusal.WRONG_LINK
        if not ls.link.peer_is_loopback:
            return SetupRefusal.NOT_LOOPBACK
        if self.fc.armed:
            return SetupRefusal.ARMED
        if keys.key is not None and not msg._signed:
            return SetupRefusal.UNSIGNED_CHANGE
        if len(msg.secret_key) != KEY_BYTES:
            return SetupRefusal.BAD_KEY
        return None

    def on_setup_signing(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.component(msg):
            return []
        why = self.refusal(ls, msg)
        if why is not None:
            self._reject("SETUP_SIGNING", why.value)
            return []
        assert self.keys is not None
        key = bytes(msg.secret_key)
        if is_zero_key(key):
            self.keys.disable()
            self.fc.events.append((mav.MAV_SEVERITY_NOTICE, "Signing disabled"))
        else:
            self.keys.set_key(key, int(msg.initial_timestamp))
            self.fc.events.append((mav.MAV_SEVERITY_NOTICE, "Signing key set"))
        return []

    def tick(self) -> None:
        """The key store's clock and periodic save."""
        if self.keys is not None:
            self.keys.tick()
