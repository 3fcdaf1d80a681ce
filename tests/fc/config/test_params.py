"""MAVLink parameters: one per tunable config leaf, checked sets that keep the old config on refusal, wire encoding."""

import dataclasses
import math
import re
import struct
from pathlib import Path

import pytest

from fc.config.params import (
    MAV_PARAM_TYPE_INT32,
    MAV_PARAM_TYPE_REAL32,
    PARAMS,
    RULES,
    ParamError,
    ParamStore,
    broken_rules,
)
from fc.config.tree import FcConfig, load_config
from fc.contracts.param_wire import decode_value, encode_value, param_id_bytes, param_id_str
from fc.contracts.schema import ConfigError, load_yaml
from fc.contracts.types import VehicleModel

ROOT = Path(__file__).resolve().parents[3]

# leaves that intentionally have no parameter, and why
NO_PARAMETER = {
    "gains.st_smc.gamma": "ST-SMC ignores gamma",
    "ideal.c_pos": "the ideal inner loop is the in-process paper harness, never flown over MAVLink",
    "ideal.filter_a_max_rad_s2": "as ideal.c_pos",
}


def leaves(obj, prefix=""):
    """(dotted path, value) of every leaf of a config instance; tuple elements as path[i]."""
    if dataclasses.is_dataclass(obj):
        for f in dataclasses.fields(obj):
            yield from leaves(getattr(obj, f.name), f"{prefix}.{f.name}" if prefix else f.name)
    elif isinstance(obj, tuple):
        for i, v in enumerate(obj):
            yield from leaves(v, f"{prefix}[{i}]")
    else:
        yield prefix, obj


def field_metadata(cfg, path):
    """The num() metadata of the dataclass field a path ends on (walking the instance, not fc.config.params)."""
    owner = cfg
    parts = path.split(".")
    for part in parts[:-1]:
        owner = getattr(owner, part)
    last = re.sub(r"\[\d+\]$", "", parts[-1])
    return {f.name: f for f in dataclasses.fields(owner)}[last].metadata


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


@pytest.fixture
def cfg():
    return load_config()


@pytest.fixture
def store(cfg):
    return ParamStore(cfg)


# ---------------------------------------------------------------- the table


def test_every_tunable_leaf_has_exactly_one_parameter(cfg):
    leaf_paths = [p for p, _ in leaves(cfg)]
    param_paths = [s.path for s in PARAMS]
    assert len(param_paths) == len(set(param_paths)), "two parameters on one leaf"
    assert set(param_paths) <= set(leaf_paths), set(param_paths) - set(leaf_paths)
    assert set(NO_PARAMETER) <= set(leaf_paths), "stale allow-list entry"
    assert not set(NO_PARAMETER) & set(param_paths)
    missing = set(leaf_paths) - set(param_paths) - set(NO_PARAMETER)
    assert not missing, f"config leaves without a parameter: {sorted(missing)}"


def test_names_are_unique_px4_style_and_fit_the_param_id():
    names = [s.name for s in PARAMS]
    assert len(names) == len(set(names))
    for n in names:
        assert re.fullmatch(r"[A-Z][A-Z0-9_]*", n) and len(n) <= 16, n


def test_ranges_and_units_come_from_the_field_metadata(cfg):
    for s in PARAMS:
        if s.kind != "float":
            continue
        meta = field_metadata(cfg, s.path)
        assert (s.lo, s.hi, s.lo_open, s.unit) == (meta["lo"], meta["hi"], meta["lo_open"], meta["unit"]), s.name


def test_enum_parameters_are_int32_and_list_every_literal_value(cfg):
    for s in PARAMS:
        assert s.description, s.name
        if s.enum is None:
            assert s.kind == "float" and s.mav_type == MAV_PARAM_TYPE_REAL32
            continue
        assert s.kind == "int32" and s.mav_type == MAV_PARAM_TYPE_INT32
        assert (s.lo, s.hi) == (0.0, len(s.enum) - 1)
    assert [s.name for s in PARAMS if s.enum] == [
        "SMC_MODE", "SMC_INNER", "APF_VARIANT", "COM_OBL_RC_ACT", "NAV_DLL_ACT",
        "MAV_PROTO_V1", "MAV_UNKNOWN_MSG", "MAV_GCS_SIGN", "MAV_API_SIGN", "MAV_SIGN_SETUP", "GF_ACTION",
        "FLW_TGT_ALT_M", "EKF2_EN"]


def test_the_params_table_is_immutable():
    assert isinstance(PARAMS, tuple) and isinstance(RULES, tuple)
    with pytest.raises(dataclasses.FrozenInstanceError):
        PARAMS[0].name = "X"  # type: ignore[misc]


def test_names_and_indices_are_stable(store):
    names = store.names()
    assert store.count == len(names) == len(PARAMS)
    assert names == ParamStore(load_config()).names()
    for i, n in enumerate(names):
        assert store.index_of(n) == i and store.name_at(i) == n
    with pytest.raises(ParamError, match="no parameter at index"):
        store.name_at(store.count)
    with pytest.raises(ParamError, match="unknown parameter"):
        store.index_of("NOPE")


# ---------------------------------------------------------------- get / set


def test_get_returns_the_config_value(store, cfg):
    values = dict(leaves(cfg))
    for s in PARAMS:
        v = store.get(s.name)
        if s.enum is not None:
            assert isinstance(v, int) and s.enum[v] == values[s.path]
        else:
            assert isinstance(v, float) and v == values[s.path], s.name


def test_mis_takeoff_alt_is_the_nav_takeoff_altitude(store):
    assert store.spec("MIS_TAKEOFF_ALT").path == "nav.takeoff_alt_m"
    assert store.get("MIS_TAKEOFF_ALT") == 2.5
    new = store.set("MIS_TAKEOFF_ALT", 12.0)
    assert new.nav.takeoff_alt_m == 12.0 and store.cfg is new


def other_value(spec, current):
    """A different valid value (within range and the cross rules for the default config)."""
    if spec.enum is not None:
        return next(i for i, v in enumerate(spec.enum) if v and v != spec.enum[current])
    if current:
        return current * 0.9 if spec.lo is None or current * 0.9 >= spec.lo else current * 1.1  # FLW_TGT_HT at its min
    return 0.1 if spec.hi is None or spec.hi > 0.0 else -0.1  # a box minimum is <= 0


WRITABLE = [s for s in PARAMS if not s.readonly]


@pytest.mark.parametrize("spec", WRITABLE, ids=lambda s: s.name)
def test_set_round_trips_and_changes_exactly_that_leaf(store, spec):
    before = dict(leaves(store.cfg))
    value = other_value(spec, store.get(spec.name))
    new = store.set(spec.name, value)
    assert store.cfg is new and isinstance(new, FcConfig)
    assert store.get(spec.name) == value
    after = dict(leaves(new))
    changed = {p for p in before if before[p] != after[p]}
    assert changed == {spec.path}


def test_enum_parameters_map_index_to_the_literal(store):
    assert store.set("SMC_MODE", 0).controller == "st_smc" and store.get("SMC_MODE") == 0
    assert store.set("SMC_MODE", 1.0).controller == "nt_st_smc" and store.get("SMC_MODE") == 1
    assert store.set("APF_VARIANT", 1).apf.variant == "khatib"


def test_failsafe_actions_use_px4_numbering(store):
    assert store.get("COM_OBL_RC_ACT") == 5  # hold = PX4 5 Hold mode
    assert store.set("COM_OBL_RC_ACT", 3).failsafe.offboard_loss_action == "rtl"
    assert store.set("COM_OBL_RC_ACT", 4).failsafe.offboard_loss_action == "land"
    assert store.get("NAV_DLL_ACT") == 1  # hold: on by default, unlike PX4's 0
    assert [store.set("NAV_DLL_ACT", i).failsafe.gcs_loss_action for i in range(4)] == ["off", "hold", "rtl", "land"]


def test_a_new_gain_reaches_the_controller_gains(store):
    from fc.contracts.types import Axis

    new = store.set("SMC_NT_X_K", 20.0)
    assert new.axis_gains(Axis.X).k1 == pytest.approx(20.0 * new.physical.c_pos)


def test_a_float32_rendering_of_a_bound_is_the_bound(store):
    assert f32(0.01) < 0.01  # what a ground station sends for the displayed minimum of NAV_MC_ALT_RAD
    assert store.set("NAV_MC_ALT_RAD", f32(0.01)).nav.takeoff_tol_m == 0.01


@pytest.mark.parametrize(
    ("name", "value", "match"),
    [
        ("NOPE_NOT_HERE", 1.0, "unknown parameter"),
        ("SMC_RATE_HZ", 250.0, "read-only"),
        ("SMC_INNER", 1, "read-only"),
        ("MDL_MASS", 3.0, "read-only"),
        ("MIS_TAKEOFF_ALT", 600.0, r"must be in \[0.5, 500\] m"),
        ("MPC_LAND_SPEED", 0.0, "must be in"),
        ("APF_KP", 0.0, r"must be in \(0, 10\]"),
        ("SMC_NT_X_K", -1.0, "must be in"),
        ("APF_KP", math.nan, "finite"),
        ("APF_ETA", math.inf, "finite"),
        ("APF_ETA", -math.inf, "finite"),
        ("SMC_MODE", math.nan, "finite"),
        ("SMC_MODE", 2.5, "must be an integer"),
        ("SMC_MODE", True, "must be a number"),
        ("APF_KP", "0.3", "must be a number"),
        ("SMC_MODE", 2, "unknown value 2"),
        ("SMC_MODE", -1, "unknown value"),
        ("COM_OBL_RC_ACT", 0, "unknown value 0"),  # PX4 Position mode: we have none
        ("NAV_DLL_ACT", 5, "unknown value 5"),  # PX4 Terminate: not offered
        ("APF_RHOMIN", 6.0, "rho_min_m: must be < rho_0_m"),  # ApfConfig.validate
        ("APF_RHO0", 0.05, "rho_min_m: must be < rho_0_m"),
        ("NAV_MC_ALT_RAD", 3.0, "NAV_MC_ALT_RAD < MIS_TAKEOFF_ALT"),
        ("SMC_NT_GAMMA", 2.0, "SMC_NT_GAMMA < 2"),
        ("APF_RATE_HZ", 600.0, "APF_RATE_HZ <= SMC_RATE_HZ"),
        ("MPC_THR_MAX", 0.5, "MPC_THR_MAX > 1/MDL_TWR"),
    ],
)
def test_a_refused_set_raises_and_keeps_the_config(store, name, value, match):
    before = store.cfg
    with pytest.raises(ParamError, match=match):
        store.set(name, value)
    assert store.cfg is before


def test_a_cross_rule_binds_both_of_its_parameters(store):
    store.set("NAV_MC_ALT_RAD", 1.0)
    store.set("MIS_TAKEOFF_ALT", 1.5)
    with pytest.raises(ParamError, match="NAV_MC_ALT_RAD < MIS_TAKEOFF_ALT"):
        store.set("MIS_TAKEOFF_ALT", 0.8)
    assert store.cfg.nav.takeoff_alt_m == 1.5


def test_idle_throttle_may_not_lift_the_vehicle(cfg):
    strong = dataclasses.replace(cfg, model=dataclasses.replace(cfg.model, thrust_to_weight=5.0))
    store = ParamStore(strong)
    store.set("MPC_THR_MIN", 0.4)  # 0.4^2 * 5 = 0.8 of the weight
    with pytest.raises(ParamError, match=r"MPC_THR_MIN < 1/sqrt\(MDL_TWR\)"):
        store.set("MPC_THR_MIN", 0.5)  # 1.25 of the weight
    assert store.cfg.nav.idle_throttle == 0.4


def test_param_error_is_a_value_error():
    assert issubclass(ParamError, ValueError)


def test_shipped_configs_keep_the_cross_rules(cfg):
    assert broken_rules(cfg) == ()
    for path in sorted((ROOT / "sim" / "profiles").glob("*.yaml")):
        model = load_yaml(VehicleModel, path)
        assert broken_rules(dataclasses.replace(cfg, model=model)) == (), path.name


def test_a_store_refuses_a_config_that_breaks_a_rule(cfg):
    bad = dataclasses.replace(cfg, nav=dataclasses.replace(cfg.nav, takeoff_tol_m=3.0))
    with pytest.raises(ConfigError, match="NAV_MC_ALT_RAD < MIS_TAKEOFF_ALT"):
        ParamStore(bad)


# ---------------------------------------------------------------- wire encoding


@pytest.mark.parametrize("v", [0, 1, -1, 2**31 - 1, -(2**31), 5])
def test_int32_is_encoded_bytewise_and_round_trips(v):
    wire = encode_value("int32", v)
    expected = struct.unpack("<f", struct.pack("<i", v))[0]
    assert struct.pack("<f", wire) == struct.pack("<f", expected) == struct.pack("<i", v)
    assert decode_value("int32", wire, MAV_PARAM_TYPE_INT32) == v


@pytest.mark.parametrize("v", [2**31, -(2**31) - 1, 0.5, True])
def test_int32_encoding_refuses_a_non_int32(v):
    with pytest.raises(ParamError, match="not an int32"):
        encode_value("int32", v)


def test_real32_is_the_nearest_float32():
    assert encode_value("float", 0.92) == f32(0.92) != 0.92
    assert decode_value("float", f32(2.5), MAV_PARAM_TYPE_REAL32) == 2.5


def test_decode_refuses_a_mismatched_wire_type():
    with pytest.raises(ParamError, match="param_type 9 for a int32"):
        decode_value("int32", 1.0, MAV_PARAM_TYPE_REAL32)
    with pytest.raises(ParamError, match="param_type 6 for a float"):
        decode_value("float", 1.0, MAV_PARAM_TYPE_INT32)


def test_mavsdk_set_takeoff_altitude_is_echoed_unchanged(store):
    # MAVSDK: PARAM_SET MIS_TAKEOFF_ALT REAL32, expects PARAM_VALUE with the same id, type and value
    wire = f32(7.3)
    name = param_id_str(param_id_bytes("MIS_TAKEOFF_ALT"))
    spec = store.spec(name)
    store.set(name, decode_value(spec.kind, wire, MAV_PARAM_TYPE_REAL32))
    assert encode_value(spec.kind, store.get(name)) == wire and spec.mav_type == MAV_PARAM_TYPE_REAL32


def test_enum_set_over_the_wire(store):
    spec = store.spec("SMC_MODE")
    wire = encode_value(spec.kind, 0)
    assert store.set("SMC_MODE", decode_value(spec.kind, wire, spec.mav_type)).controller == "st_smc"
    assert struct.pack("<f", encode_value(spec.kind, store.get("SMC_MODE"))) == struct.pack("<i", 0)


def test_param_id_is_16_bytes_nul_padded():
    assert param_id_bytes("SMC_MODE") == b"SMC_MODE" + b"\0" * 8
    assert param_id_bytes("COM_DISARM_PRFLT") == b"COM_DISARM_PRFLT"  # 16 chars: no NUL
    with pytest.raises(ParamError, match="longer than 16"):
        param_id_bytes("A" * 17)


@pytest.mark.parametrize("raw", [b"SMC_MODE\0\0\0\0\0\0\0\0", b"SMC_MODE", "SMC_MODE", "SMC_MODE\0\0\0",
                                 bytearray(b"SMC_MODE\0junk")])
def test_param_id_str_accepts_bytes_or_str(raw):
    assert param_id_str(raw) == "SMC_MODE"


# PX4's follow-target parameters as MAVSDK's follow_me plugin reads them at creation (name, PX4 default, wire type)
FLW_TGT = (("FLW_TGT_HT", 8.0, MAV_PARAM_TYPE_REAL32), ("FLW_TGT_DST", 8.0, MAV_PARAM_TYPE_REAL32),
           ("FLW_TGT_FA", 180.0, MAV_PARAM_TYPE_REAL32), ("FLW_TGT_RS", 0.1, MAV_PARAM_TYPE_REAL32),
           ("FLW_TGT_ALT_M", 0, MAV_PARAM_TYPE_INT32), ("FLW_TGT_MAX_VEL", 5.0, MAV_PARAM_TYPE_REAL32))


@pytest.mark.parametrize("name,default,mav_type", FLW_TGT)
def test_px4_follow_target_parameters_exist_with_px4_defaults_and_types(store, name, default, mav_type):
    assert store.get(name) == pytest.approx(default)
    assert store.spec(name).mav_type == mav_type


def test_follow_target_parameters_keep_px4_ranges(store):
    # Given PX4's minimums (FLW_TGT_HT >= 8, FLW_TGT_DST >= 1) and the follow angle in [-180, 180]
    for name, bad in (("FLW_TGT_HT", 7.5), ("FLW_TGT_DST", 0.5), ("FLW_TGT_FA", 181.0), ("FLW_TGT_RS", 1.5),
                      ("FLW_TGT_ALT_M", 3), ("FLW_TGT_MAX_VEL", -1.0)):
        with pytest.raises(ParamError):
            store.set(name, bad)
    # an accepted set is what the follow law reads
    cfg = store.set("FLW_TGT_FA", -90.0)
    cfg = store.set("FLW_TGT_ALT_M", 2)
    assert cfg.follow.angle_deg == -90.0 and cfg.follow.alt_mode == "3d"
