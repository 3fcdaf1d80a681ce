"""Every parameter has a finite range, and a set outside it (or non-finite) is refused with no change."""

import math

import pytest

from fc.config.params import PARAMS, ParamError, ParamStore
from fc.config.tree import load_config
from fc.contracts.param_wire import f32

FLOATS = [s for s in PARAMS if s.kind == "float"]
HOSTILE = (math.nan, math.inf, -math.inf, 1e38, -1e38)


def just_outside(spec):
    """Values just beyond each end of the range (lo itself when lo is open), distinct from the bound in float32."""
    if spec.kind == "int32":
        return [-1.0, float(len(spec.enum))] + [float(i) for i, v in enumerate(spec.enum) if not v]
    out = []
    for bound, sign in ((spec.lo, -1.0), (spec.hi, 1.0)):
        step = max(abs(bound) * 1e-3, 1e-3)
        out.append(bound + sign * step)
    if spec.lo_open:
        out.append(spec.lo)
    assert all(f32(v) not in (f32(spec.lo), f32(spec.hi)) or v == spec.lo for v in out)
    return out


@pytest.mark.parametrize("spec", FLOATS, ids=lambda s: s.name)
def test_every_float_parameter_has_a_finite_range_that_holds_its_default(spec):
    assert spec.lo is not None and spec.hi is not None, spec.name
    assert math.isfinite(spec.lo) and math.isfinite(spec.hi) and spec.lo < spec.hi, spec.name
    value = ParamStore(load_config()).get(spec.name)
    assert (spec.lo < value if spec.lo_open else spec.lo <= value) and value <= spec.hi, spec.name


@pytest.mark.parametrize("spec", PARAMS, ids=lambda s: s.name)
def test_a_hostile_or_out_of_range_set_is_refused_and_changes_nothing(spec):
    store = ParamStore(load_config())
    before, value = store.cfg, store.get(spec.name)
    for bad in (*HOSTILE, *just_outside(spec)):
        with pytest.raises(ParamError):
            store.set(spec.name, bad)
        assert store.cfg is before and store.get(spec.name) == value, (spec.name, bad)


def test_gf_action_uses_px4_numbering_and_refuses_terminate():
    store = ParamStore(load_config())
    assert store.get("GF_ACTION") == 2  # Hold, PX4's default
    assert [store.set("GF_ACTION", i).fence.action for i in (0, 1, 2, 3, 5)] == ["none", "warn", "hold", "rtl", "land"]
    before = store.cfg
    with pytest.raises(ParamError, match="unknown value 4"):
        store.set("GF_ACTION", 4)  # Terminate: PX4 needs CBRK_FLIGHTTERM; we have no flight termination
    assert store.cfg is before
