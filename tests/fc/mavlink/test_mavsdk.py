"""The real MAVSDK library (native binding) flies quadsitl: sim and fc processes in lockstep on loopback."""

import asyncio
import math
import time

import pytest

mavsdk = pytest.importorskip("mavsdk.asyncio")

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk  # noqa: E402
from mavsdk.asyncio.plugins.action import ActionAsync  # noqa: E402
from mavsdk.asyncio.plugins.follow_me import FollowMeAsync  # noqa: E402
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync  # noqa: E402
from mavsdk.asyncio.plugins.offboard import OffboardAsync  # noqa: E402
from mavsdk.asyncio.plugins.param import ParamAsync  # noqa: E402
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync  # noqa: E402
from mavsdk.plugins.follow_me import Config as FollowConfig  # noqa: E402
from mavsdk.plugins.follow_me import TargetLocation  # noqa: E402
from mavsdk.plugins.mission_raw import MissionItem  # noqa: E402
from mavsdk.plugins.offboard import PositionNedYaw  # noqa: E402
from mavsdk.plugins.param import ParamError, ParamResult  # noqa: E402
from mavsdk.plugins.telemetry import FlightMode, LandedState  # noqa: E402

from fc.contracts.geometry import ned_to_geodetic  # noqa: E402
from sim.app.harness import Stack  # noqa: E402

HOME = (47.397742, 8.545594, 488.0)
WALL_S = 90.0


class Drone:
    """A MAVSDK connection to one quadsitl stack, driven from a private event loop."""

    def __init__(self, tmp, max_speed=None):
        self.stack = Stack(tmp, max_speed=max_speed)
        self.runner = asyncio.Runner()
        self.t_start = time.monotonic()
        self.stack.start_sim()
        self.stack.start_fc()
        self.run(self._connect())

    def run(self, coro, timeout_s=WALL_S):
        return self.runner.run(asyncio.wait_for(coro, timeout_s))

    async def _connect(self):
        self.mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        await self.mavsdk.add_any_connection(f"udpin://127.0.0.1:{self.stack.ports.api_remote}")
        self.system = await self.mavsdk.first_autopilot(timeout_s=30.0)
        self.t_connected = time.monotonic() - self.t_start
        self.action = ActionAsync(self.system)
        self.telemetry = TelemetryAsync(self.system)
        self.offboard = OffboardAsync(self.system)
        self.param = ParamAsync(self.system)
        self.mission = MissionRawAsync(self.system)
        async for h in self.telemetry.subscribe_health():
            if h.is_armable and h.is_local_position_ok and h.is_global_position_ok and h.is_home_position_ok:
                break
        self.t_healthy = time.monotonic() - self.t_start

    async def first(self, gen, cond=lambda _x: True):
        async for x in gen:
            if cond(x):
                return x
        raise AssertionError("stream ended")

    async def ned(self):
        pv = await self.first(self.telemetry.subscribe_position_velocity_ned())
        return (pv.position.north_m, pv.position.east_m, pv.position.down_m)

    async def settle_at(self, target, tol_m, hold_s=1.0):
        """Wait until the position stays within tol of target for hold_s of sim time."""
        since = None
        async for pv in self.telemetry.subscribe_position_velocity_ned():
            p = (pv.position.north_m, pv.position.east_m, pv.position.down_m)
            d = math.dist(p, target)
            if d <= tol_m:
                since = since or time.monotonic()
                if time.monotonic() - since >= hold_s / 5:  # lockstep runs faster than the wall clock
                    return d
            else:
                since = None

    def close(self):
        async def destroy():
            self.mavsdk.destroy()

        try:
            self.run(destroy(), 10)
        finally:
            self.runner.close()
            self.stack.stop()


@pytest.fixture(scope="module")
def drone(tmp_path_factory):
    d = Drone(tmp_path_factory.mktemp("mavsdk"))
    yield d
    d.close()


@pytest.fixture
def paced_drone(tmp_path):
    """A stack whose lockstep runs at most 2x wall clock (PX4 SITL runs at 1x): for a client that streams on
    the wall clock, so the sim time between its reads and its sends stays small on a loaded machine."""
    d = Drone(tmp_path, max_speed=2.0)
    yield d
    d.close()


def test_connects_and_reports_healthy(drone):
    assert drone.t_connected < 10.0 and drone.t_healthy < 15.0

    async def check():
        assert not await drone.first(drone.telemetry.subscribe_armed())
        assert await drone.first(drone.telemetry.subscribe_landed_state()) == LandedState.ON_GROUND
        assert await drone.first(drone.telemetry.subscribe_flight_mode()) == FlightMode.HOLD
        att = await drone.first(drone.telemetry.subscribe_attitude_euler())
        assert abs(att.roll_deg) < 1.0 and abs(att.pitch_deg) < 1.0
        pos = await drone.first(drone.telemetry.subscribe_position())
        assert pos.latitude_deg == pytest.approx(HOME[0], abs=1e-6)
        assert pos.absolute_altitude_m == pytest.approx(HOME[2], abs=0.5)
        h = await drone.first(drone.telemetry.subscribe_health())
        assert h.is_armable and h.is_home_position_ok and h.is_global_position_ok

    drone.run(check())


def test_param_get_set_round_trip(drone):
    async def check():
        await drone.param.set_param_float("MPC_LAND_SPEED", 0.9)
        assert await drone.param.get_param_float("MPC_LAND_SPEED") == pytest.approx(0.9)
        await drone.param.set_param_float("MPC_LAND_SPEED", 0.7)
        assert await drone.param.get_param_int("SMC_MODE") == 1

    drone.run(check())


def test_a_refused_param_set_reports_value_out_of_range_and_keeps_the_value(drone):
    # The fc answers PARAM_ERROR (VALUE_OUT_OF_RANGE) then the PARAM_VALUE in force; MAVSDK ends the set on the
    # first (it used to retry on the unchanged PARAM_VALUE and report TIMEOUT). Unknown names: DOES_NOT_EXIST.
    async def check():
        before = await drone.param.get_param_float("MPC_LAND_SPEED")  # range 0.1..5 m/s
        with pytest.raises(ParamError) as refused:
            await drone.param.set_param_float("MPC_LAND_SPEED", 50.0)
        assert refused.value.result == ParamResult.VALUE_OUT_OF_RANGE
        assert await drone.param.get_param_float("MPC_LAND_SPEED") == before
        with pytest.raises(ParamError) as unknown_set:
            await drone.param.set_param_float("NO_SUCH_PARAM", 1.0)
        with pytest.raises(ParamError) as unknown_get:
            await drone.param.get_param_float("NO_SUCH_PARAM")
        assert unknown_set.value.result == unknown_get.value.result == ParamResult.DOES_NOT_EXIST

    drone.run(check())


def test_imu_rate_request_and_the_sensor_streams_arrive_within_8_s(drone):
    """telemetry.set_rate_imu (SET_MESSAGE_INTERVAL HIGHRES_IMU) is accepted; imu, scaled pressure and odometry
    arrive; on the ground the accelerometer holds up the weight (FRD: -g on z)."""
    async def first_within(gen, wall_s=8.0):
        return await asyncio.wait_for(drone.first(gen), wall_s)

    async def check():
        await drone.telemetry.set_rate_imu(50.0)
        imu = await first_within(drone.telemetry.subscribe_imu())
        assert imu.acceleration_frd.down_m_s2 == pytest.approx(-9.81, abs=0.5)
        assert abs(imu.acceleration_frd.forward_m_s2) < 0.5 and abs(imu.angular_velocity_frd.down_rad_s) < 0.1
        assert imu.temperature_degc == pytest.approx(15.0, abs=20.0)
        pressure = await first_within(drone.telemetry.subscribe_scaled_pressure())
        assert 900.0 < pressure.absolute_pressure_hpa < 1020.0  # 488 m AMSL
        odo = await first_within(drone.telemetry.subscribe_odometry())
        assert abs(odo.position_body.z_m) < 0.5 and abs(odo.velocity_body.x_m_s) < 0.1

    drone.run(check(), 30.0)


def test_takeoff_goto_offboard_return_and_land(drone):
    async def fly():
        await drone.action.set_takeoff_altitude(5.0)
        await drone.action.arm()
        await drone.action.takeoff()
        d = await drone.settle_at((0.0, 0.0, -5.0), 0.3)
        assert d <= 0.3
        await drone.first(drone.telemetry.subscribe_landed_state(), lambda s: s == LandedState.IN_AIR)

        # goto_location 10 m North, at 7 m (AMSL altitude)
        lat, lon, _ = ned_to_geodetic((10.0, 0.0, 0.0), *HOME)
        await drone.action.goto_location(lat, lon, HOME[2] + 7.0, 0.0)
        assert await drone.settle_at((10.0, 0.0, -7.0), 0.5) <= 0.5

        # offboard position setpoint (PX4's mavsdk_tests acceptance: 0.3 m). MAVSDK repeats the setpoint at
        # 20 Hz of wall time: lockstep above 20x real time spaces them more than PX4's default 1 s loss timeout
        # of sim time apart, so widen it, as a PX4 user running lockstep that fast would
        await drone.param.set_param_float("COM_OF_LOSS_T", 10.0)
        await drone.offboard.set_position_ned(PositionNedYaw(5.0, 5.0, -6.0, 0.0))
        await drone.offboard.start()
        assert await drone.first(drone.telemetry.subscribe_flight_mode()) == FlightMode.OFFBOARD
        for _ in range(200):
            await drone.offboard.set_position_ned(PositionNedYaw(5.0, 5.0, -6.0, 0.0))
            p = await drone.ned()
            if math.dist(p, (5.0, 5.0, -6.0)) < 0.3:
                break
            await asyncio.sleep(0.05)  # the 20 Hz setpoint stream a MAVSDK app sends (wall clock by design)
        assert math.dist(await drone.ned(), (5.0, 5.0, -6.0)) < 0.3
        await drone.offboard.stop()

        # return to launch, land and auto-disarm
        await drone.action.set_return_to_launch_altitude(8.0)
        await drone.action.return_to_launch()
        await drone.first(drone.telemetry.subscribe_armed(), lambda a: not a)
        p = await drone.ned()
        assert math.hypot(p[0], p[1]) < 1.0 and abs(p[2]) < 0.1

    drone.run(fly(), 180.0)


def test_mission_raw_upload_and_run_to_completion(drone):
    def wp(seq, n, e, alt):
        lat, lon, _ = ned_to_geodetic((n, e, 0.0), *HOME)
        return MissionItem(seq, 6, 16, 1 if seq == 0 else 0, 1, 0.0, 1.0, 0.0, math.nan,
                           round(lat * 1e7), round(lon * 1e7), alt, 0)

    plan = [wp(0, 0.0, 0.0, 5.0), wp(1, 8.0, 0.0, 5.0), wp(2, 8.0, 8.0, 6.0), wp(3, 0.0, 8.0, 5.0)]

    async def fly():
        await drone.first(drone.telemetry.subscribe_health(), lambda h: h.is_armable)
        await drone.mission.upload_mission(plan)
        down = await drone.mission.download_mission()
        assert [(i.seq, i.command, i.x, i.y) for i in down] == [(i.seq, i.command, i.x, i.y) for i in plan]
        await drone.action.arm()
        await drone.mission.start_mission()
        assert await drone.first(drone.telemetry.subscribe_flight_mode(),
                                 lambda m: m == FlightMode.MISSION) == FlightMode.MISSION
        prog = await drone.first(drone.mission.subscribe_mission_progress(), lambda p: p.current == p.total)
        assert prog.total == 4
        p = await drone.ned()
        assert math.dist(p, (0.0, 8.0, -5.0)) < 1.5
        await drone.action.land()
        await drone.first(drone.telemetry.subscribe_armed(), lambda a: not a)

    drone.run(fly(), 180.0)


def test_follow_me_waits_for_its_target_then_follows_it_at_the_configured_offset(paced_drone):
    """MAVSDK's documented order: create the plugin (it reads six FLW_TGT_* parameters), set_config, start()
    (Follow Target with no target yet: PX4 waits in the mode), then set_target_location along a moving path.

    The target is where the test computes it from the sim time it read before sending; the fc gets it later by
    the client's latency, which unpaced lockstep turns into seconds of sim time on a loaded machine (a 4.7-7.6
    m follow error at 1.5 m/s): this stack is paced, as PX4's."""
    drone = paced_drone
    speed_m_s, n0, e0 = 1.5, 0.0, 0.0  # the target walks North from home, at home's height

    async def sim_time_s():
        return (await drone.first(drone.telemetry.subscribe_imu())).timestamp_us * 1e-6

    async def fly():
        # the plugin's reads are answered at once with the vehicle's values (PX4's: MAVSDK's own default
        # for the tangential speed is 8 m/s, PX4's FLW_TGT_MAX_VEL 5 m/s)
        t0 = time.monotonic()
        follow = FollowMeAsync(drone.system)
        while (await follow.get_config()).max_tangential_vel_m_s != 5.0:
            assert time.monotonic() - t0 < 5.0, "follow_me's parameter reads were not answered"
            await asyncio.sleep(0.05)
        t1 = time.monotonic()
        assert await drone.param.get_param_float("FLW_TGT_DST") == pytest.approx(8.0)  # no stalled param call
        assert time.monotonic() - t1 < 2.0
        want = FollowConfig(follow_height_m=10.0, follow_distance_m=6.0, responsiveness=0.2,
                            altitude_mode=FollowConfig.FollowAltitudeMode.CONSTANT, max_tangential_vel_m_s=4.0,
                            follow_angle_deg=90.0)  # 6 m to the right of the target's course, 10 m above home
        await follow.set_config(want)
        got = await follow.get_config()
        assert (got.follow_height_m, got.follow_distance_m, got.follow_angle_deg, got.altitude_mode) == (
            10.0, 6.0, 90.0, FollowConfig.FollowAltitudeMode.CONSTANT)
        assert got.responsiveness == pytest.approx(0.2) and got.max_tangential_vel_m_s == pytest.approx(4.0)
        assert await drone.param.get_param_float("FLW_TGT_FA") == pytest.approx(90.0)
        assert await drone.param.get_param_int("FLW_TGT_ALT_M") == 0
        # MAVSDK sends a target when set_target_location is called (and once a second of wall time): in
        # lockstep that is seconds of sim time apart (tens of seconds while this process waits for a core on a
        # loaded machine), so widen the target-loss timeout (FT_LOSS_T) to its maximum, as for offboard's
        # COM_OF_LOSS_T above
        await drone.param.set_param_float("FT_LOSS_T", 60.0)

        await drone.action.set_takeoff_altitude(5.0)
        await drone.action.arm()
        await drone.action.takeoff()
        await drone.first(drone.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD)
        await follow.start()
        # no target yet: it stays in Follow Target (it fell to Hold at once before), holding
        s0 = await sim_time_s()
        while await sim_time_s() - s0 < 3.0:
            assert await drone.first(drone.telemetry.subscribe_flight_mode()) == FlightMode.FOLLOW_ME
            await asyncio.sleep(0.05)
        assert math.hypot(*(await drone.ned())[:2]) < 0.5  # still over home

        # the target walks North; set_target_location works once the heartbeat shows Follow Target
        s0 = await sim_time_s()
        errors = []
        while (t := await sim_time_s() - s0) < 30.0:
            n = n0 + speed_m_s * t
            lat, lon, alt = ned_to_geodetic((n, e0, 0.0), *HOME)
            try:
                await follow.set_target_location(TargetLocation(lat, lon, alt, speed_m_s, 0.0, 0.0))
            except Exception as exc:  # NOT_ACTIVE until MAVSDK sees the mode in a heartbeat (1 Hz of wall time)
                assert t < 5.0, f"set_target_location refused after start(): {exc}"
            if t > 20.0:  # settled: 6 m East of the target (right of its course North), 10 m above home
                # the target where it is when the position is read: the read bracketed by two sim-time reads (a
                # loaded machine lets the lockstep sim run on between the awaits), the sample kept if tight
                a = await sim_time_s()
                p = await drone.ned()
                b = await sim_time_s()
                if b - a <= 0.2:
                    n_at = n0 + speed_m_s * ((a + b) / 2.0 - s0)
                    errors.append(math.dist(p, (n_at, e0 + 6.0, -10.0)))
            await asyncio.sleep(0.02)
        assert await drone.first(drone.telemetry.subscribe_flight_mode()) == FlightMode.FOLLOW_ME
        assert len(errors) >= 5 and max(errors) < 0.5, f"follow error {max(errors):.2f} m of {len(errors)} samples"
        print(f"\nfollow_me: {len(errors)} samples after 20 s, follow error max {max(errors):.3f} m")
        await follow.stop()
        await drone.action.land()
        await drone.first(drone.telemetry.subscribe_armed(), lambda a: not a)

    drone.run(fly(), 120.0)
