"""fc.contracts.mav is pymavlink's development dialect, as PX4's SITL build: a strict superset of common (same ids,
fields, CRC extras and numbers), with the standard-modes messages the fc sends; extended by quadsitl's dialect file
(PROTOCOL_VERSION), whose committed mavgen output cannot drift from the XML."""

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pymavlink
import pytest
from pymavlink.dialects.v20 import common

import fc.contracts
from fc.contracts import quadsitl
from fc.contracts.mav import extend, mav


def test_every_common_message_is_the_same_on_the_wire():
    for msgid, cls in common.mavlink_map.items():
        dev = mav.mavlink_map[msgid]
        assert (dev.msgname, dev.crc_extra, dev.fieldnames, dev.fieldtypes, dev.array_lengths) == (
            cls.msgname, cls.crc_extra, cls.fieldnames, cls.fieldtypes, cls.array_lengths), cls.msgname


def test_every_common_number_keeps_its_value():
    names = [k for k in dir(common) if k.isupper() and isinstance(getattr(common, k), int)]
    changed = [k for k in names if getattr(mav, k) != getattr(common, k)]
    assert changed == ["MAV_CMD_ENUM_END"]  # development adds commands past common's last one


def test_the_messages_the_fc_needs_beyond_common_are_there():
    extra = {mav.mavlink_map[i].msgname for i in set(mav.mavlink_map) - set(common.mavlink_map)}
    assert {"AVAILABLE_MODES", "CURRENT_MODE", "AVAILABLE_MODES_MONITOR"} <= extra
    assert mav.MAVLink_param_error_message.id in common.mavlink_map  # PARAM_ERROR: in common already


# ------------------------------------------------------------------ quadsitl's extension (fc/contracts/quadsitl.xml)
CONTRACTS = Path(fc.contracts.__file__).parent
COMMITTED_WITH_PYMAVLINK = "2.4.50"  # the pymavlink whose mavgen wrote quadsitl.py (regenerate with it, or update)
# MAVLink's PROTOCOL_VERSION as its generated C library has it (c_library_v2 mavlink_msg_protocol_version.h:
# MAVLINK_MSG_ID_300_CRC 217, MAVLINK_MSG_ID_300_LEN 22): an outside check that the XML is the standard's message
STANDARD_PROTOCOL_VERSION_CRC_EXTRA, STANDARD_PROTOCOL_VERSION_LEN = 217, 22


def wire(cls):
    """What a message is on the wire: its id, name, fields in wire order with their types, and CRC extra."""
    return (cls.id, cls.msgname, cls.ordered_fieldnames, cls.fieldtypes, cls.array_lengths, cls.crc_extra,
            cls.unpacker.format)


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory):
    """mavgen's output for quadsitl.xml now, run as the fc/contracts/mav.py docstring says, and its text."""
    out = tmp_path_factory.mktemp("mavgen") / "quadsitl.py"
    subprocess.run([sys.executable, "-m", "pymavlink.tools.mavgen", "--lang=Python3", "--wire-protocol=2.0",
                    f"--output={out}", "quadsitl.xml"], cwd=CONTRACTS, check=True, capture_output=True)
    spec = importlib.util.spec_from_file_location("quadsitl_regenerated", out)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module, out.read_text()


def test_the_committed_extension_defines_on_the_wire_what_the_xml_defines(regenerated):
    module, _ = regenerated
    assert {i: wire(c) for i, c in module.mavlink_map.items()} == {i: wire(c) for i, c in quadsitl.mavlink_map.items()}


@pytest.mark.skipif(pymavlink.__version__ != COMMITTED_WITH_PYMAVLINK, reason="another pymavlink's mavgen writes "
                    "other code (the wire check above still holds)")
def test_the_committed_extension_is_mavgens_output_of_the_xml(regenerated):
    _, text = regenerated
    assert text == (CONTRACTS / "quadsitl.py").read_text(), "regenerate fc/contracts/quadsitl.py (mav.py docstring)"


def test_the_extension_only_adds_messages_development_lacks():
    # each extra message is ours in the merged dialect (pymavlink's development has no message of that id: had it
    # one, extend would have kept it), and no name is there twice
    assert set(quadsitl.mavlink_map) and all(mav.mavlink_map[i] is c for i, c in quadsitl.mavlink_map.items())
    names = [c.msgname for c in mav.mavlink_map.values()]
    assert len(names) == len(set(names))
    assert not set(quadsitl.mavlink_map) & set(common.mavlink_map)


def test_protocol_version_is_mavlinks_message_and_round_trips_through_the_dialect():
    cls = mav.MAVLink_protocol_version_message
    assert (cls.id, mav.MAVLINK_MSG_ID_PROTOCOL_VERSION, cls.crc_extra, cls.unpacker.size) == (
        mav.mavlink_map[cls.id].id, cls.id, STANDARD_PROTOCOL_VERSION_CRC_EXTRA, STANDARD_PROTOCOL_VERSION_LEN)
    tx, rx = mav.MAVLink(None, 1, 1), mav.MAVLink(None, 255, 190)
    rx.robust_parsing = True
    frame = tx.protocol_version_encode(200, 100, 200, list(range(8)), list(range(8, 16))).pack(tx)
    (got,) = rx.parse_buffer(frame)
    assert (got.get_type(), got.version, got.min_version, got.max_version, got.spec_version_hash,
            got.library_version_hash) == ("PROTOCOL_VERSION", 200, 100, 200, list(range(8)), list(range(8, 16)))
    bad = bytearray(frame)
    bad[-1] ^= 0xFF  # the CRC (with its CRC extra) is checked like any message's
    assert [m.get_type() for m in rx.parse_buffer(bytes(bad))] == ["BAD_DATA"]


def test_extend_keeps_a_message_the_dialect_already_has_and_runs_once():
    base = ModuleType("newer_pymavlink")
    base.mavlink_map = {mav.MAVLINK_MSG_ID_PROTOCOL_VERSION: object}
    base.MAVLink = type("MAVLink", (), {})
    assert extend(base, quadsitl) == ()
    assert base.mavlink_map == {mav.MAVLINK_MSG_ID_PROTOCOL_VERSION: object} and not vars(base.MAVLink).get(
        "protocol_version_send")
    assert extend(mav, quadsitl) == ()  # done once at import: nothing left to add
