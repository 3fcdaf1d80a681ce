"""The fc process follows a target streamed over real Zenoh, holds when the stream stops, resumes on return."""

import math

import zenoh

from fc.types import Obstacle, WorldSnapshot
from fc.world_link import zenoh_config
from gcs.world_publisher import WorldPublisher
from sim.harness import free_port, running_stack

ARM, TAKEOFF, SET_MODE = 400, 22, 176
FOLLOW, HOLD = (4 << 16) | (8 << 24), (4 << 16) | (3 << 24)
TARGET = (5.0, 3.0, -4.0)


def test_follow_target_from_the_zenoh_stream_then_hold_then_resume(tmp_path):
    port = free_port()
    with running_stack(tmp_path, fc_args=("--world", "--zenoh-listen", f"tcp/127.0.0.1:{port}")) as (_s, gcs):
        session = zenoh.open(zenoh_config("peer", connect=[f"tcp/127.0.0.1:{port}"]))
        pub = WorldPublisher(session, vehicle=1)
        try:
            gcs.wait_armable()
            assert gcs.command(ARM, 1).result == 0
            assert gcs.command(TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, math.nan).result == 0
            gcs.wait("LOCAL_POSITION_NED", lambda m: m.z < -2.3, 60.0)

            def stream_until(cond, limit=3000):
                # one target sample per telemetry message: the stream is paced by the flight, not by sleeps
                for k in range(limit):
                    m = gcs.wait("LOCAL_POSITION_NED", timeout_s=10.0)
                    pub.publish(WorldSnapshot(k * 0.02, Obstacle("target", TARGET)))
                    if cond(m):
                        return m
                raise AssertionError("condition not reached")

            stream_until(lambda _m: True)
            assert gcs.command(SET_MODE, 1, 4, 8).result == 0  # AUTO.FOLLOW_TARGET
            m = stream_until(lambda m: math.dist((m.x, m.y, m.z), TARGET) < 0.3)
            assert math.dist((m.x, m.y, m.z), TARGET) < 0.3
            # the stream stops: Hold within the stale time, said so
            st = gcs.wait("STATUSTEXT", lambda s: "Target lost" in s.text, 30.0)
            assert st is not None
            gcs.wait("HEARTBEAT", lambda hb: hb.custom_mode == HOLD, 10.0)
            # the stream returns: following again (heartbeats come at 1 Hz of wall time)
            for k in range(20000):
                pub.publish(WorldSnapshot(100.0 + k * 0.02, Obstacle("target", TARGET)))
                m = gcs.wait(("HEARTBEAT", "LOCAL_POSITION_NED"), timeout_s=10.0)
                if m.get_type() == "HEARTBEAT" and m.custom_mode == FOLLOW:
                    break
            else:
                raise AssertionError("did not resume Follow-target")
        finally:
            pub.close()
            session.close()
