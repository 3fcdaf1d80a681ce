"""PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET over fc.config.params.ParamStore. Pure.

A PARAM_SET is checked (type, range, cross rules) and applied live; the value in force (the old one after
a refusal) is echoed on every link, as PX4 does. A refusal is also answered to its sender with PARAM_ERROR
(MAVLink's parameter error, which MAVSDK reads): VALUE_OUT_OF_RANGE, READ_ONLY, or DOES_NOT_EXIST for a name we
do not have (then no PARAM_VALUE); a PARAM_REQUEST_READ of an unknown name or index gets DOES_NOT_EXIST.
`_HASH_CHECK` as PX4: the hash of the set first in a PARAM_REQUEST_LIST answer and on a read by name (QGC loads from
its cache when it matches), and a PARAM_SET of it (QGC's "stop sending") is taken silently.
"""

from __future__ import annotations

import enum
from typing import Any

from fc.config.params import ParamStore
from fc.contracts.mav import mav
from fc.contracts.param_wire import (
    HASH_CHECK,
    HASH_CHECK_INDEX,
    ParamError,
    decode_value,
    encode_value,
    hash_check,
    param_id_bytes,
    param_id_str,
    uint32_as_float,
)
from fc.flight.controller import FlightController
from fc.mavlink.routing import Address, Handler, Rejections, Reply
from fc.mavlink.telemetry import LinkState


class Refusal(enum.IntEnum):
    """Why a parameter request was refused, as its MAV_PARAM_ERROR. A param_type that does not match the
    parameter has no error of its own in pymavlink's dialect: it is answered with the PARAM_VALUE alone."""

    DOES_NOT_EXIST = mav.MAV_PARAM_ERROR_DOES_NOT_EXIST
    VALUE_OUT_OF_RANGE = mav.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE
    READ_ONLY = mav.MAV_PARAM_ERROR_READ_ONLY


NO_INDEX = -1  # PARAM_ERROR.param_index when the param_id names the parameter


def param_error(msg: Any, param_id: bytes, index: int, why: Refusal) -> Any:
    """PARAM_ERROR to the sender of `msg`."""
    return mav.MAVLink_param_error_message(msg.get_srcSystem(), msg.get_srcComponent(), param_id, index, int(why))


class ParamService:
    """The parameter protocol of one vehicle."""

    def __init__(self, store: ParamStore, fc: FlightController, address: Address, reject: Rejections):
        self.store = store
        self.fc = fc
        self.address = address
        self.reject = reject

    def handlers(self) -> dict[str, Handler]:
        return {
            "PARAM_REQUEST_LIST": self.on_param_request_list,
            "PARAM_REQUEST_READ": self.on_param_request_read,
            "PARAM_SET": self.on_param_set,
        }

    def value_message(self, name: str) -> Any:
        store = self.store
        spec = store.spec(name)
        value = encode_value(spec.kind, store.get(name))
        return mav.MAVLink_param_value_message(param_id_bytes(name), value, spec.mav_type, store.count,
                                               store.index_of(name))

    def hash_message(self) -> Any:
        """PX4's `_HASH_CHECK` PARAM_VALUE: the set's hash (UINT32), index -1 (65535 on the wire)."""
        store = self.store
        h = hash_check((name, store.spec(name).kind, store.get(name)) for name in store.names())
        return mav.MAVLink_param_value_message(param_id_bytes(HASH_CHECK), uint32_as_float(h),
                                               mav.MAV_PARAM_TYPE_UINT32, store.count, HASH_CHECK_INDEX)

    def on_param_request_list(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.system(msg):
            return []
        return [Reply(self.hash_message())] + [Reply(self.value_message(name)) for name in self.store.names()]

    def on_param_request_read(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.component(msg):
            return []
        store = self.store
        if msg.param_index < 0 and param_id_str(msg.param_id) == HASH_CHECK:
            return [Reply(self.hash_message())]
        try:
            name = store.name_at(msg.param_index) if msg.param_index >= 0 else param_id_str(msg.param_id)
            store.spec(name)
        except (ParamError, KeyError, IndexError):
            self.reject("param read", "unknown parameter")
            by_index = msg.param_index >= 0
            return [Reply(param_error(msg, b"" if by_index else _raw_id(msg.param_id),
                                      msg.param_index if by_index else NO_INDEX, Refusal.DOES_NOT_EXIST))]
        return [Reply(self.value_message(name))]

    def on_param_set(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.component(msg):
            return []
        name = param_id_str(msg.param_id)
        if name == HASH_CHECK:  # QGC loaded from its cache: PX4 stops the list, and answers nothing
            return []
        try:
            spec = self.store.spec(name)
            pid = param_id_bytes(name)
        except (ParamError, KeyError):
            self.reject("param set", f"unknown {name}"[:30])
            return [Reply(param_error(msg, _raw_id(msg.param_id), NO_INDEX, Refusal.DOES_NOT_EXIST))]
        replies: list[Reply] = []
        try:
            value = decode_value(spec.kind, msg.param_value, msg.param_type)
        except (ParamError, ValueError) as exc:
            self._tell(name, exc)  # a param_type that is not the parameter's: the PARAM_VALUE says which it is
        else:
            try:
                cfg = self.store.set(name, value)
                self.fc.reconfigure(cfg)
            except (ParamError, ValueError) as exc:
                self._tell(name, exc)
                why = Refusal.READ_ONLY if spec.readonly else Refusal.VALUE_OUT_OF_RANGE
                replies.append(Reply(param_error(msg, pid, NO_INDEX, why)))  # first: MAVSDK ends the set on it
        return [*replies, Reply(self.value_message(name), to_all=True)]

    def _tell(self, name: str, exc: Exception) -> None:
        """One WARNING event naming the parameter once (the store's refusals name it already)."""
        text = str(exc)
        self.fc.events.append((mav.MAV_SEVERITY_WARNING, text if text.startswith(name) else f"{name}: {text}"))


def _raw_id(param_id: Any) -> bytes:
    """A received param_id as the 16 bytes to echo (pymavlink gives str or bytes)."""
    raw = param_id.encode("latin-1", "replace") if isinstance(param_id, str) else bytes(param_id)
    return raw[:16]
