"""The fake-simulator target: the real fc loop (FcLoop, SimClient) against the fuzzers' fake sim on a real socket.

The fake sim (sim.app.fuzz.fakesim.FakeSim, driven a period at a time) listens on a free loopback port as PX4's
simulators do; the fc connects, and each period the fake sim sends what `python -m sim` sends (the plant's
HIL_STATE_QUATERNION, HIL_GPS at the GPS rate and HIL_SENSOR from the seeded noisy sensor models, sim time in
whole periods) and waits, with a wall-clock deadline, for the HIL_ACTUATOR_CONTROLS answering it; the plant
then steps with those motors (lockstep). The fc flies on its config's estimator, as `python -m fc` builds it:
the onboard EKF (the default) or the truth. Hostile bytes go in between good periods; every HIL_SENSOR (id 0)
among them must be answered too. The fc loop runs in a thread of this process; an exception escaping it is
counted.
"""

from __future__ import annotations

import math
import threading
import time
import traceback
from typing import Any

from fc.config.tree import FcConfig, load_config
from fc.contracts.mav import mav
from fc.contracts.modes import Mode
from fc.estimation.ekf import Ekf
from fc.estimation.estimator import TruthEstimator
from fc.flight.controller import FlightController
from fc.links.loop import FcLoop
from fc.links.sim_link import SimClient
from fc.links.udp import MavUdpLink
from fc.mavlink.server import GcsServer
from sim.app.fuzz.fakesim import FakeSim, hil_sensor_times, hil_state
from sim.app.fuzz.target import CLIENT_COMPID, GCS_SYSID, SYSID, Peer, fingerprint, udp_port

__all__ = ["SimTarget", "hil_sensor_times"]


def quat_angle_deg(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    """The rotation angle between two unit quaternions [deg]."""
    d = abs(sum(x * y for x, y in zip(a, b, strict=True)))
    return math.degrees(2.0 * math.acos(min(1.0, d)))


class SimTarget:
    """The fc process's parts (FcLoop over SimClient, the config's estimator, GcsServer on a real GCS link) in a
    thread, a FakeSim feeding it (seeded noisy sensors, `noise`) and a legitimate GCS (sysid 255) on loopback."""

    def __init__(self, cfg: FcConfig | None = None, *, noise: bool = True, seed: int = 0):
        cfg = cfg or load_config()
        self.fc = FlightController(cfg)
        self.sim = FakeSim(0, SYSID, noise=noise, seed=seed, rate_hz=cfg.control_rate_hz)
        self.est: Ekf | TruthEstimator = (Ekf(cfg.ekf, self.fc.origin, cfg.control_rate_hz)
                                          if cfg.estimator == "ekf" else TruthEstimator(self.fc.origin))
        self.gcs = Peer("gcs", GCS_SYSID, CLIENT_COMPID)
        self.gcs_link = MavUdpLink("gcs", ("127.0.0.1", udp_port()), self.gcs.address, SYSID)
        self.server = GcsServer(self.fc, [self.gcs_link], self.fc.origin, SYSID)
        self.loop = FcLoop(self.fc, SimClient("127.0.0.1", self.sim.port, SYSID), self.est, self.server,
                           sensor=self.server.view.sensor)  # fuzzed HIL_SENSOR reaches HIGHRES_IMU / SCALED_PRESSURE
        self.crashes = 0
        self.crash_log: list[str] = []
        self._thread = threading.Thread(target=self._run, name="fc-loop", daemon=True)
        self.sim.peer_alive = self._thread.is_alive
        self._thread.start()
        self.sim.accept(timeout_s=10.0)

    def _run(self) -> None:
        try:
            self.loop.run()
        except Exception:
            self.crashes += 1
            self.crash_log.append(traceback.format_exc(limit=-8))

    @property
    def ekf(self) -> Ekf | None:
        return self.est if isinstance(self.est, Ekf) else None

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    @property
    def gcs_addr(self) -> tuple[str, int]:
        host, port = self.gcs_link.sock.getsockname()
        return str(host), int(port)

    def periods(self, n: int, stale: bool = False) -> int:
        """n good periods (`stale`: with a NaN state, the state gone stale); how many were answered (stops at the
        first that is not)."""
        self.sim.stale = stale
        try:
            for k in range(n):
                if self.sim.period() is None:
                    return k
            return n
        finally:
            self.sim.stale = False

    def command(self, cmd: int, *params: float, timeout_s: float = 5.0) -> list[Any]:
        """One COMMAND_LONG from the GCS; its COMMAND_ACKs (the sim keeps stepping meanwhile)."""
        p = list(params) + [0.0] * (7 - len(params))
        self.gcs.clear()
        self.gcs.send(mav.MAVLink_command_long_message(SYSID, 1, cmd, 0, *p), self.gcs_addr)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.periods(1)
            self.gcs.read()
            acks = [m for m in self.gcs.inbox if m.get_type() == "COMMAND_ACK" and m.command == cmd]
            if acks:
                self.periods(2)
                self.gcs.read()
                return [m for m in self.gcs.inbox if m.get_type() == "COMMAND_ACK" and m.command == cmd]
        return []

    def take_off(self, max_periods: int = 15_000) -> bool:
        """Arm and take off (MIS_TAKEOFF_ALT) through the GCS link; whether it reached Hold in the air in time."""
        for cmd, params in ((mav.MAV_CMD_COMPONENT_ARM_DISARM, (1.0,)), (mav.MAV_CMD_NAV_TAKEOFF, (math.nan,) * 7)):
            if [a.result for a in self.command(cmd, *params)] != [mav.MAV_RESULT_ACCEPTED]:
                return False
        for _ in range(max_periods):
            if self.fc.mode is Mode.HOLD and not self.fc.landed and self.sim.world.plant.raw_state[2] < -2.0:
                return True
            if self.sim.period() is None:
                return False
        return False

    def statustexts(self) -> list[str]:
        self.gcs.read()
        return [m.text for m in self.gcs.inbox if m.get_type() == "STATUSTEXT"]

    def fingerprint(self) -> dict[str, str]:
        return fingerprint(self.fc, self.server)

    def hil_state(self) -> Any:
        """The corpus's HilState of the plant now (the good values a hostile frame starts from)."""
        return hil_state(self.sim.world)

    def state_error_m(self) -> float:
        """How far the fc's state is from the plant's truth [m] (inf without a state)."""
        st = self.est.state()
        if st is None:
            return math.inf
        x = self.sim.world.plant.raw_state
        return math.dist(st.p_ned_m, (x[0], x[1], x[2]))

    def attitude_error_deg(self) -> float:
        """The rotation from the fc's attitude to the plant's true one [deg] (inf without a state)."""
        st = self.est.state()
        if st is None:
            return math.inf
        x = self.sim.world.plant.raw_state
        return quat_angle_deg(st.q_wxyz, (x[6], x[7], x[8], x[9]))

    def close(self) -> None:
        self.loop.stop()
        self._thread.join(timeout=10.0)
        self.loop.sim.close()
        self.sim.close()
        self.gcs.close()
        self.gcs_link.close()
