"""The real MAVSDK's health flags on a live stack (sim and fc processes, lockstep, loopback): true when they are, false
when their cause is present. MAVSDK derives them (telemetry_impl.cpp) from SYS_STATUS (gyro, accel, mag: present and
healthy; global position: the GPS bit; local position: the GPS bit, or any LOCAL_POSITION_NED; armable: the
PREARM_CHECK bit) and from HOME_POSITION (home). With the truth estimator the position flags are true once the state
flows; the estimator's verdicts on them are tested without MAVSDK in test_estimator_telemetry.py."""

import asyncio

import pytest

mavsdk = pytest.importorskip("mavsdk.asyncio")

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk  # noqa: E402
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync  # noqa: E402

from sim.app.harness import Stack  # noqa: E402

FLAGS = ("is_gyrometer_calibration_ok", "is_accelerometer_calibration_ok", "is_magnetometer_calibration_ok",
         "is_local_position_ok", "is_global_position_ok", "is_home_position_ok", "is_armable")
WALL_S = 30.0


def flags(h):
    return {name: getattr(h, name) for name in FLAGS}


async def first(gen, cond, timeout_s=WALL_S):
    async def scan():
        async for x in gen:
            if cond(x):
                return x
        raise AssertionError("stream ended")

    return await asyncio.wait_for(scan(), timeout_s)


def test_the_health_flags_are_true_on_a_healthy_stack_and_false_without_the_sensors(tmp_path):
    stack = Stack(tmp_path)
    runner = asyncio.Runner()
    drone = None
    try:
        stack.start_sim()
        stack.start_fc()

        async def connect():
            m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
            await m.add_any_connection(f"udpin://127.0.0.1:{stack.ports.api_remote}")
            system = await m.first_autopilot(timeout_s=WALL_S)
            return m, TelemetryAsync(system)

        drone, telemetry = runner.run(connect())
        # Given a healthy stack: every flag comes true (the truth's estimate is valid; home set on the ground)
        healthy = runner.run(first(telemetry.subscribe_health(), lambda h: all(flags(h).values())))
        assert all(flags(healthy).values())
        # When the simulator dies (no sensor data, no state)
        stack.kill("sim")
        # Then the sensor, position and arming flags go false; the home stays known (MAVSDK never unsets it)
        sick = runner.run(first(telemetry.subscribe_health(),
                                lambda h: not (h.is_gyrometer_calibration_ok or h.is_global_position_ok)))
        assert flags(sick) == {"is_gyrometer_calibration_ok": False, "is_accelerometer_calibration_ok": False,
                               "is_magnetometer_calibration_ok": False, "is_local_position_ok": False,
                               "is_global_position_ok": False, "is_home_position_ok": True, "is_armable": False}
    except BaseException:
        print(stack.logs())
        raise
    finally:
        if drone is not None:
            async def destroy():
                drone.destroy()

            runner.run(destroy())
        runner.close()
        stack.stop()
