"""Replies go on the link that asked: mission upload re-requests and the timeout cancel of an API-link upload."""

from link_rig import AUTOPILOT_VERSION, REQUEST_MESSAGE, Rig

from fc.contracts.mav import mav


def test_upload_re_requests_and_timeout_cancel_go_to_the_asking_link(tmp_path):
    rig = Rig(tmp_path)
    try:
        rig.server.missions.retry_timeout_s = 0.05  # wall clock: keep the test short
        rig.server.missions.max_retries = 2
        gcs = rig.client("gcs")
        gcs.command(REQUEST_MESSAGE, AUTOPILOT_VERSION)  # a ground station on the GCS link too
        rig.ack(gcs, REQUEST_MESSAGE)
        api = rig.client("api", sysid=245)
        api.send(mav.MAVLink_mission_count_message(1, 1, 3, mav.MAV_MISSION_TYPE_MISSION))
        ack = rig.wait_for(api, lambda m: m.get_type() == "MISSION_ACK")
        assert ack.type == mav.MAV_MISSION_OPERATION_CANCELLED
        requests = [m for m in api.seen if m.get_type() == "MISSION_REQUEST_INT"]
        assert len(requests) == 3 and all(m.seq == 0 for m in requests)  # the first request and 2 re-requests
        gcs.read()
        assert not [m for m in gcs.seen if m.get_type() in ("MISSION_REQUEST_INT", "MISSION_ACK")]
    finally:
        rig.close()
