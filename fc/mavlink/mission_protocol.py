"""The MAVLink mission protocol (upload, download, clear, set current) as state machines on plain data. Pure.

The link calls one `MissionProtocol.on_*` per MISSION_* message already addressed to us (sender = its
(sysid, compid)) and sends back the small frozen `Out*` dataclasses (pymavlink field names); `tick(now_s)`
drives the timeouts on the caller's clock (wall time). The behaviour, PX4's with our choices marked, is
in fc/mavlink/README.md ("Missions")."""

from __future__ import annotations

from dataclasses import dataclass, replace

from fc.flight.events import SEV_CRITICAL, SEV_WARNING
from fc.flight.mission import (
    TIME_EPS_S,
    MissionItem,
    MissionResult,
    MissionState,
    MissionType,
)
from fc.flight.mission_store import MissionStore

Sender = tuple[int, int]  # (sysid, compid) of the ground station

RETRY_TIMEOUT_S = 0.5  # PX4 MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT
MAX_RETRIES = 9  # re-requests before an upload is cancelled: 10 silent periods = PX4's 5 s protocol timeout
PROTOCOL_TIMEOUT_S = 5.0  # PX4 MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT
MAX_DOWNLOADS = 8  # concurrent download sessions (one per sender)
TOTAL_NO_MISSION = 0xFFFF  # MISSION_CURRENT.total without a mission (PX4: UINT16_MAX)

# MISSION_CURRENT.mission_mode (the MISSION_MODE enum is newer than pymavlink's common dialect)
MISSION_MODE_UNKNOWN, MISSION_MODE_ACTIVE, MISSION_MODE_SUSPENDED = 0, 1, 2

_TRANSFER_TYPES = (MissionType.MISSION, MissionType.FENCE, MissionType.RALLY)


# ---------------------------------------------------------------------- outgoing messages
@dataclass(frozen=True, slots=True)
class OutRequestInt:
    """MISSION_REQUEST_INT."""

    target_system: int
    target_component: int
    seq: int
    mission_type: int


@dataclass(frozen=True, slots=True)
class OutCount:
    """MISSION_COUNT."""

    target_system: int
    target_component: int
    count: int
    mission_type: int


@dataclass(frozen=True, slots=True)
class OutItem:
    """MISSION_ITEM_INT: the target, then the item's fields (`item.to_fields()`)."""

    target_system: int
    target_component: int
    item: MissionItem


@dataclass(frozen=True, slots=True)
class OutAck:
    """MISSION_ACK."""

    target_system: int
    target_component: int
    type: MissionResult
    mission_type: int


@dataclass(frozen=True, slots=True)
class OutCurrent:
    """MISSION_CURRENT (broadcast)."""

    seq: int
    total: int
    mission_state: MissionState
    mission_mode: int


@dataclass(frozen=True, slots=True)
class OutItemReached:
    """MISSION_ITEM_REACHED (broadcast)."""

    seq: int


@dataclass(frozen=True, slots=True)
class OutStatusText:
    """STATUSTEXT (broadcast; text <= 50 characters)."""

    severity: int
    text: str


Out = OutRequestInt | OutCount | OutItem | OutAck | OutCurrent | OutItemReached | OutStatusText


# ---------------------------------------------------------------------- transfer sessions
@dataclass
class _Upload:
    partner: Sender
    mission_type: int
    count: int
    items: list[MissionItem]
    last_tx_s: float
    retries: int = 0


@dataclass
class _Download:
    mission_type: int
    items: tuple[MissionItem, ...]
    last_rx_s: float
    sent_upto: int = 0  # one past the highest seq sent


def _ack(to: Sender, result: MissionResult, mission_type: int) -> OutAck:
    return OutAck(to[0], to[1], result, mission_type)


class MissionProtocol:
    """The vehicle side of the mission protocol on one `MissionStore` (see the module doc)."""

    def __init__(self, store: MissionStore, *, retry_timeout_s: float = RETRY_TIMEOUT_S,
                 max_retries: int = MAX_RETRIES, protocol_timeout_s: float = PROTOCOL_TIMEOUT_S,
                 max_downloads: int = MAX_DOWNLOADS):
        self.store = store
        self.retry_timeout_s = retry_timeout_s
        self.max_retries = max_retries
        self.protocol_timeout_s = protocol_timeout_s
        self.max_downloads = max_downloads
        self._upload: _Upload | None = None
        self._downloads: dict[Sender, _Download] = {}
        self._last_upload: tuple[Sender, int] | None = None  # (partner, count) of the last accepted upload

    @property
    def uploading(self) -> Sender | None:
        """The partner of the upload in progress, if any."""
        return self._upload.partner if self._upload is not None else None

    @property
    def downloading(self) -> tuple[Sender, ...]:
        return tuple(self._downloads)

    def current_message(self) -> OutCurrent:
        """MISSION_CURRENT for the stored mission and the executor's progress."""
        store = self.store
        n = store.count()
        mode = MISSION_MODE_ACTIVE if store.mission_mode_active else MISSION_MODE_SUSPENDED
        return OutCurrent(store.current_seq, n if n else TOTAL_NO_MISSION, store.mission_state(), mode)

    # ------------------------------------------------------------------ upload
    def on_count(self, sender: Sender, count: int, mission_type: int, now_s: float) -> list[Out]:
        """MISSION_COUNT: start (or restart) an upload."""
        if mission_type not in _TRANSFER_TYPES:
            return [_ack(sender, MissionResult.INVALID, mission_type)]
        up = self._upload
        if up is not None:
            if up.partner != sender:
                return [_ack(sender, MissionResult.DENIED, mission_type)]
            if up.mission_type == mission_type and up.count == count and not up.items:
                up.last_tx_s = now_s  # our first MISSION_REQUEST_INT was lost
                return [OutRequestInt(sender[0], sender[1], 0, mission_type)]
            self._upload = None  # the partner starts over: the partial upload is dropped
        self._downloads.pop(sender, None)
        self._last_upload = None
        if mission_type != MissionType.MISSION:
            if count == 0:
                return [_ack(sender, MissionResult.ACCEPTED, mission_type)]
            return [_ack(sender, MissionResult.UNSUPPORTED, mission_type),
                    OutStatusText(SEV_WARNING, "Geofence and rally points not supported")]
        if count < 0 or count > self.store.capacity:
            return [_ack(sender, MissionResult.NO_SPACE, mission_type),
                    OutStatusText(SEV_CRITICAL, f"Mission refused: {count} items, max {self.store.capacity}")]
        if count == 0:
            self.store.clear(MissionType.MISSION)
            return [_ack(sender, MissionResult.ACCEPTED, mission_type), self.current_message()]
        self._upload = _Upload(sender, mission_type, count, [], now_s)
        return [OutRequestInt(sender[0], sender[1], 0, mission_type)]

    def on_item(self, sender: Sender, item: MissionItem, now_s: float) -> list[Out]:
        """MISSION_ITEM_INT: the next item of the upload."""
        up = self._upload
        if up is None or up.partner != sender:
            if up is not None:
                return [_ack(sender, MissionResult.DENIED, item.mission_type)]
            if self._last_upload is not None and self._last_upload == (sender, item.seq + 1) \
                    and item.mission_type == MissionType.MISSION:
                return [_ack(sender, MissionResult.ACCEPTED, item.mission_type)]  # our ACK was lost
            return [_ack(sender, MissionResult.ERROR, item.mission_type),
                    OutStatusText(SEV_WARNING, "Mission item ignored: no upload")]
        expected = len(up.items)
        if item.mission_type != up.mission_type:
            return self._abort(MissionResult.ERROR, f"Mission upload: item {item.seq} of wrong type")
        if item.seq < expected:
            up.last_tx_s = now_s
            return [OutRequestInt(sender[0], sender[1], expected, up.mission_type)]
        if item.seq > expected:
            return self._abort(MissionResult.INVALID_SEQUENCE,
                               f"Mission upload: item {item.seq}, expected {expected}")
        result = self.store.item_check(item)
        if result is not None:
            return self._abort(result, f"Mission item {item.seq} refused: {result.name}")
        up.items.append(item)
        up.retries = 0
        up.last_tx_s = now_s
        if len(up.items) < up.count:
            return [OutRequestInt(sender[0], sender[1], len(up.items), up.mission_type)]
        self._upload = None
        self.store.replace(up.items)
        self._last_upload = (sender, up.count)
        return [_ack(sender, MissionResult.ACCEPTED, up.mission_type), self.current_message()]

    def _abort(self, result: MissionResult, why: str) -> list[Out]:
        up = self._upload
        assert up is not None
        self._upload = None
        return [_ack(up.partner, result, up.mission_type), OutStatusText(SEV_CRITICAL, why[:50])]

    # ------------------------------------------------------------------ download
    def on_request_list(self, sender: Sender, mission_type: int, now_s: float) -> list[Out]:
        """MISSION_REQUEST_LIST: start a download of a snapshot of the list."""
        if mission_type not in _TRANSFER_TYPES:
            return [_ack(sender, MissionResult.INVALID, mission_type)]
        if self._upload is not None and self._upload.partner == sender:
            self._upload = None  # the partner gave up its upload
        items = tuple(replace(it, current=int(it.seq == self.store.current_seq))
                      for it in self.store.items(mission_type))
        if not items:
            self._downloads.pop(sender, None)
            return [OutCount(sender[0], sender[1], 0, mission_type)]
        if sender not in self._downloads and len(self._downloads) >= self.max_downloads:
            return [_ack(sender, MissionResult.DENIED, mission_type)]
        self._downloads[sender] = _Download(mission_type, items, now_s)
        return [OutCount(sender[0], sender[1], len(items), mission_type)]

    def on_request(self, sender: Sender, seq: int, mission_type: int, now_s: float) -> list[Out]:
        """MISSION_REQUEST_INT or the legacy MISSION_REQUEST: answered with MISSION_ITEM_INT."""
        d = self._downloads.get(sender)
        if d is None or d.mission_type != mission_type:
            return []  # no download from this sender: PX4 ignores it (some OSDs send stray requests)
        d.last_rx_s = now_s
        if not (0 <= seq < len(d.items)):
            del self._downloads[sender]
            return [_ack(sender, MissionResult.INVALID_SEQUENCE, mission_type)]
        d.sent_upto = max(d.sent_upto, seq + 1)
        return [OutItem(sender[0], sender[1], d.items[seq])]

    def on_ack(self, sender: Sender, result: int, mission_type: int, now_s: float) -> list[Out]:
        """MISSION_ACK from the client: ends its download, or cancels its upload (old mission kept)."""
        d = self._downloads.get(sender)
        if d is not None and d.mission_type == mission_type:
            del self._downloads[sender]
        up = self._upload
        if up is not None and up.partner == sender and up.mission_type == mission_type:
            self._upload = None
        return []

    # ------------------------------------------------------------------ clear, set current
    def on_clear_all(self, sender: Sender, mission_type: int, now_s: float) -> list[Out]:
        """MISSION_CLEAR_ALL: clear and acknowledge (DENIED during another sender's upload)."""
        if mission_type not in (*_TRANSFER_TYPES, MissionType.ALL):
            return [_ack(sender, MissionResult.INVALID, mission_type)]
        up = self._upload
        if up is not None:
            if up.partner != sender:
                return [_ack(sender, MissionResult.DENIED, mission_type)]
            self._upload = None
        self._last_upload = None
        if mission_type in (MissionType.MISSION, MissionType.ALL):
            self.store.clear(mission_type)
            return [_ack(sender, MissionResult.ACCEPTED, mission_type), self.current_message()]
        return [_ack(sender, MissionResult.ACCEPTED, mission_type)]

    def on_set_current(self, sender: Sender, seq: int, now_s: float) -> list[Out]:
        """MISSION_SET_CURRENT: MISSION_CURRENT with the new seq, or the old one and a STATUSTEXT."""
        if self.store.set_current(seq):
            return [self.current_message()]
        return [self.current_message(), OutStatusText(SEV_CRITICAL, f"Set current item {seq}: not in mission")]

    # ------------------------------------------------------------------ time
    def tick(self, now_s: float) -> list[Out]:
        """Timeouts: re-request a silent upload, cancel it after the retries, drop dead downloads."""
        out: list[Out] = []
        up = self._upload
        if up is not None and now_s - up.last_tx_s >= self.retry_timeout_s - TIME_EPS_S:
            if up.retries >= self.max_retries:
                out += self._abort(MissionResult.OPERATION_CANCELLED, "Mission upload timed out")
            else:
                up.retries += 1
                up.last_tx_s = now_s
                out.append(OutRequestInt(up.partner[0], up.partner[1], len(up.items), up.mission_type))
        for sender, d in list(self._downloads.items()):
            if now_s - d.last_rx_s >= self.protocol_timeout_s - TIME_EPS_S:
                del self._downloads[sender]
                if d.sent_upto < len(d.items):
                    out.append(OutStatusText(SEV_WARNING, "Mission download timed out"))
        return out
