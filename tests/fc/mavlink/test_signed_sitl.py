"""A signed fc as real processes (sim + fc, lockstep, loopback): a signing ground station flies it on the signed-only
GCS link, an unsigned one is refused, and MAVSDK (which cannot sign) arms it on the unsigned loopback API link."""

import asyncio
import math
import socket

import pytest

from fc.contracts.mav import mav
from fc.links.signing_keys import write_key_file
from sim.app.harness import Stack, running_stack

KEY = bytes(range(7, 39))
ARM, TAKEOFF, LAND, REQUEST_MESSAGE = (mav.MAV_CMD_COMPONENT_ARM_DISARM, mav.MAV_CMD_NAV_TAKEOFF,
                                       mav.MAV_CMD_NAV_LAND, mav.MAV_CMD_REQUEST_MESSAGE)


def armed(hb):
    return bool(hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)


@pytest.fixture
def key_file(tmp_path):
    path = tmp_path / "signing.key"
    write_key_file(path, KEY, 0)
    return path


def test_a_signing_ground_station_flies_a_signed_fc(tmp_path, key_file):
    with running_stack(tmp_path, signing_key=key_file) as (stack, gcs):
        assert gcs.wait("HEARTBEAT")._signed
        gcs.wait_armable()
        assert gcs.command(ARM, 1).result == mav.MAV_RESULT_ACCEPTED
        assert gcs.command(TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, math.nan).result == 0  # to 2.5 m
        gcs.wait("LOCAL_POSITION_NED", lambda m: m.z < -2.3, 60.0)
        # an unsigned ground station on another port, with the GCS's system id, asks for a landing: refused
        intruder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        forger = mav.MAVLink(None, 255, 190)
        intruder.sendto(mav.MAVLink_command_long_message(1, 1, LAND, 0, 0, 0, 0, 0, 0, 0, 0).pack(forger),
                        ("127.0.0.1", stack.ports.gcs_bind))
        assert gcs.command(REQUEST_MESSAGE, 148).result == mav.MAV_RESULT_ACCEPTED  # answered after the forgery
        assert not [m for m in gcs.seen if m.get_type() == "COMMAND_ACK" and m.command == LAND]
        assert armed(gcs.wait("HEARTBEAT"))
        intruder.setblocking(False)
        with pytest.raises(BlockingIOError):
            intruder.recv(65536)  # no telemetry for it either
        intruder.close()
        assert gcs.command(LAND).result == mav.MAV_RESULT_ACCEPTED
        gcs.wait("HEARTBEAT", lambda hb: not armed(hb), 120.0)


def test_mavsdk_arms_a_signed_fc_on_the_unsigned_loopback_api_link(tmp_path, key_file):
    pytest.importorskip("mavsdk.asyncio")
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    # real time: in lockstep COM_DISARM_PRFLT (10 s of sim time) can disarm before the 1 Hz heartbeat shows the arm
    stack = Stack(tmp_path, signing_key=key_file, lockstep=False)

    async def fly():
        drone = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        await drone.add_any_connection(f"udpin://127.0.0.1:{stack.ports.api_remote}")
        system = await drone.first_autopilot(timeout_s=30.0)
        action, telemetry = ActionAsync(system), TelemetryAsync(system)
        async for h in telemetry.subscribe_health():
            if h.is_armable:
                break
        await action.arm()
        async for a in telemetry.subscribe_armed():
            if a:
                break
        await action.disarm()

    try:
        stack.start_sim()
        stack.start_fc()
        with asyncio.Runner() as runner:
            runner.run(asyncio.wait_for(fly(), 90.0))
    except BaseException:
        print(stack.logs())
        raise
    finally:
        stack.stop()
