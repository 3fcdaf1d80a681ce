"""QGroundControl's connect sequence, played by pymavlink against the fc process: fast answers, no stalls."""

import time

from sim.app.harness import running_stack

PARAM_REQUEST_LIST_DONE_S = 2.0


def test_qgc_connect_sequence_finishes_quickly(tmp_path):
    with running_stack(tmp_path) as (_stack, gcs):
        t0 = time.monotonic()
        mav = gcs.mav
        # 1. AUTOPILOT_VERSION via REQUEST_MESSAGE
        ack = gcs.command(512, 148, timeout_s=2.0)
        assert ack.result == 0
        av = gcs.wait("AUTOPILOT_VERSION", timeout_s=2.0)
        assert av.capabilities & 4 and av.capabilities & 8192
        # 2. component information over MAVLink FTP: a fast NAK
        payload = [0] * 251
        payload[3] = 4  # OpenFileRO
        mav.file_transfer_protocol_send(0, 1, 1, payload)
        nak = gcs.wait("FILE_TRANSFER_PROTOCOL", timeout_s=2.0)
        assert nak.payload[3] == 129
        # 3. the full parameter list
        mav.param_request_list_send(1, 1)
        first = gcs.wait("PARAM_VALUE", timeout_s=2.0)
        got = {first.param_index}
        while len(got) < first.param_count:
            got.add(gcs.wait("PARAM_VALUE", timeout_s=2.0).param_index)
        # 4. mission, fence and rally download
        for mission_type in (0, 1, 2):
            mav.mission_request_list_send(1, 1, mission_type)
            count = gcs.wait("MISSION_COUNT", lambda m, t=mission_type: m.mission_type == t, 2.0)
            assert count.count == 0
            mav.mission_ack_send(1, 1, 0, mission_type)
        elapsed = time.monotonic() - t0
        print(f"QGC connect sequence: {elapsed:.3f} s")
        assert elapsed < PARAM_REQUEST_LIST_DONE_S, f"connect sequence took {elapsed:.2f} s"
