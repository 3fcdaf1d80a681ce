"""PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET over fc.config.params.ParamStore. Pure.

A PARAM_SET is checked (type, range, cross rules) and applied live; the value in force (the old one after
a refusal) is echoed on every link, as PX4 does.
"""

from __future__ import annotations

from typing import Any

from fc.config.params import ParamStore
from fc.contracts.mav import mav
from fc.contracts.param_wire import ParamError, decode_value, encode_value, param_id_bytes, param_id_str
from fc.flight.controller import FlightController
from fc.mavlink.routing import Address, Handler, Rejections, Reply
from fc.mavlink.telemetry import LinkState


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

    def on_param_request_list(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.system(msg):
            return []
        return [Reply(self.value_message(name)) for name in self.store.names()]

    def on_param_request_read(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.component(msg):
            return []
        store = self.store
        try:
            name = store.name_at(msg.param_index) if msg.param_index >= 0 else param_id_str(msg.param_id)
            store.spec(name)
        except (ParamError, KeyError, IndexError):
            self.reject("param read", "unknown parameter")
            return []
        return [Reply(self.value_message(name))]

    def on_param_set(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.component(msg):
            return []
        name = param_id_str(msg.param_id)
        try:
            spec = self.store.spec(name)
        except (ParamError, KeyError):
            self.reject("param set", f"unknown {name}"[:30])
            return []
        try:
            value = decode_value(spec.kind, msg.param_value, msg.param_type)
            cfg = self.store.set(name, value)
            self.fc.reconfigure(cfg)
        except (ParamError, ValueError) as exc:
            text = str(exc)  # the store's refusals name the parameter already: say it once
            self.fc.events.append((mav.MAV_SEVERITY_WARNING, text if text.startswith(name) else f"{name}: {text}"))
        return [Reply(self.value_message(name), to_all=True)]
