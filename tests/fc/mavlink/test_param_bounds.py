"""PARAM_SET over the parameter service: NaN, +-inf, +-1e38 and just-outside-range values change nothing."""

import math
import struct

import pytest
from fake_link import FakeLink

from fc.config.params import PARAMS
from fc.config.tree import load_config
from fc.contracts.mav import mav
from fc.contracts.param_wire import encode_value
from fc.estimation.estimator import HomeOrigin
from fc.flight.controller import FlightController
from fc.mavlink.server import GcsServer

F32_MAX = struct.unpack("<f", struct.pack("<I", 0x7F7FFFFF))[0]


def wire_values(spec):
    """(param_value, param_type) pairs a hostile ground station sends for `spec`."""
    if spec.kind == "int32":
        ints = [-1, len(spec.enum), 2**31 - 1] + [i for i, v in enumerate(spec.enum) if not v]
        return [(encode_value("int32", i), spec.mav_type) for i in ints] + [(math.nan, spec.mav_type)]
    step_lo, step_hi = max(abs(spec.lo) * 1e-3, 1e-3), max(abs(spec.hi) * 1e-3, 1e-3)
    values = [math.nan, math.inf, -math.inf, 1e38, -1e38, F32_MAX, spec.lo - step_lo, spec.hi + step_hi]
    return [(v, spec.mav_type) for v in values]


@pytest.fixture(scope="module")
def rig():
    gcs = FakeLink("gcs")
    fc = FlightController(load_config())
    server = GcsServer(fc, [gcs], HomeOrigin(), 1)
    server.sim_link_ok = True
    return server, gcs


def test_every_parameter_refuses_hostile_values_over_the_wire_and_echoes_the_old_one(rig):
    server, gcs = rig
    store = server.params
    for spec in PARAMS:
        before, old = store.cfg, store.get(spec.name)
        for value, ptype in wire_values(spec):
            gcs.sent.clear()
            gcs.deliver(mav.MAVLink_param_set_message(1, 1, spec.name.encode(), value, ptype))
            server.poll()
            echo = [m for m in gcs.sent if m.get_type() == "PARAM_VALUE"]
            assert store.cfg is before and server.fc.cfg is before, (spec.name, value)
            assert len(echo) == 1 and echo[0].param_value == encode_value(spec.kind, old), (spec.name, value)
