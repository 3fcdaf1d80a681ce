"""fc.contracts.signing without sockets: the key file codec, timestamps, the fixed check's bookkeeping."""

import pytest

from fc.contracts.mav import mav
from fc.contracts.signing import (
    EPOCH_2015_UNIX_S,
    SigReject,
    decode_key_file,
    encode_key_file,
    install,
    is_zero_key,
    timestamp_ticks,
)

KEY = bytes(range(32))


def test_the_key_file_round_trips_in_px4s_layout():
    data = encode_key_file(KEY, 123456789)
    assert len(data) == 40 and data[:32] == KEY and int.from_bytes(data[32:], "little") == 123456789
    assert decode_key_file(data) == (KEY, 123456789)
    assert decode_key_file(KEY) == (KEY, 0)  # a bare 32-byte key


@pytest.mark.parametrize("data", [b"", bytes(31), bytes(41), bytes(40)])
def test_a_file_that_is_not_a_key_is_refused(data):
    with pytest.raises(ValueError):
        decode_key_file(data)


def test_timestamps_count_10_us_since_2015():
    assert timestamp_ticks(EPOCH_2015_UNIX_S + 1.5) == 150_000 and timestamp_ticks(0.0) == 0
    assert is_zero_key(bytes(32)) and not is_zero_key(KEY)


def test_a_bad_tag_never_moves_the_stream_timestamp_and_is_counted():
    tx, forger, rx = (mav.MAVLink(None, 255, 190) for _ in range(3))
    rx.robust_parsing = True
    install(tx, KEY, 10**10)
    install(forger, bytes(range(1, 33)), 10**12)
    install(rx, KEY, 10**10)
    hb = mav.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)
    assert rx.parse_buffer(hb.pack(tx))[0]._signed
    stamps = dict(rx.signing.stream_timestamps)
    assert rx.parse_buffer(hb.pack(forger))[0].get_type() == "BAD_DATA"
    assert rx.signing.stream_timestamps == stamps and rx.signing.rejects == {SigReject.BAD_SIGNATURE: 1}
    assert rx.parse_buffer(hb.pack(tx))[0]._signed
