"""fc.contracts.mav is pymavlink's development dialect, as PX4's SITL build: a strict superset of common (same ids,
fields, CRC extras and numbers), with the standard-modes messages the fc sends."""

from pymavlink.dialects.v20 import common

from fc.contracts.mav import mav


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
