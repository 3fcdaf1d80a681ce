"""The fake-simulator target: the real fc loop (FcLoop, SimClient) against a fake sim on a real TCP socket.

The fake sim listens on a free loopback port as PX4's simulators do; the fc connects, and each period the
fake sim sends the plant's HIL_STATE_QUATERNION and HIL_SENSOR (ideal sensors, sim time in whole periods)
and waits, with a wall-clock deadline, for the HIL_ACTUATOR_CONTROLS answering it; the plant then steps
with those motors (lockstep). Hostile bytes go in between good periods; every HIL_SENSOR (id 0) among them
must be answered too. The fc loop runs in a thread of this process; an exception escaping it is counted.
"""

from __future__ import annotations

import math
import select
import socket
import threading
import time
import traceback
from collections.abc import Callable
from typing import Any

from fc.config.tree import FcConfig, load_config
from fc.contracts.hil_codec import (
    MSG_ID_HIL_ACTUATOR_CONTROLS,
    MSG_ID_HIL_SENSOR,
    HilStreamParser,
    encode_hil_sensor,
    encode_hil_state_quaternion,
)
from fc.contracts.mav import mav
from fc.contracts.modes import Mode
from fc.estimation.estimator import TruthEstimator
from fc.flight.controller import FlightController
from fc.links.loop import FcLoop
from fc.links.sim_link import SimClient
from fc.links.udp import MavUdpLink
from fc.mavlink.server import GcsServer
from sim.app.fuzz.target import CLIENT_COMPID, GCS_SYSID, SYSID, Peer, fingerprint, udp_port
from sim.links.sim_link import motors_from_controls
from sim.plant.params import load_profile
from sim.plant.plant import Plant
from sim.plant.sensors import HIL_SENSOR_FIELDS_UPDATED, SensorConfig, Sensors

ANSWER_TIMEOUT_S = 5.0  # wall clock: an fc that has not answered by then has hung (a failure, not a wait)
SIM_COMPID = 51
ALIVE_CHECK_S = 0.05  # while waiting for an answer, check this often that the fc loop still runs


def hil_sensor_times(data: bytes) -> list[int]:
    """The time_usec of every well-formed HIL_SENSOR with id 0 in `data` (each must be answered)."""
    return [f.fields[0] for f in HilStreamParser().feed(data)
            if f.msgid == MSG_ID_HIL_SENSOR and f.fields is not None and f.fields[-1] == 0]


class FakeSim:
    """The sim end of PX4's simulator API on a real socket, with the plant in process."""

    def __init__(self, cfg: FcConfig):
        self.listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen(1)
        self.conn: socket.socket | None = None
        self.plant = Plant(load_profile("paper"))
        self.sensors = Sensors(SensorConfig(enabled=False), cfg.control_rate_hz)
        self.period_us = round(1e6 / cfg.control_rate_hz)
        self._n_sub = 2
        self.k = 1  # periods sent (t = k * period; PX4's clock starts after 0)
        self._seq = 0
        self._parser = HilStreamParser()
        self.answers: list[tuple[int, tuple[float, ...], int]] = []  # (time_usec, controls[:4], mode)
        self.peer_alive: Callable[[], bool] = lambda: True  # False: the fc is gone, stop waiting for it

    @property
    def port(self) -> int:
        return int(self.listener.getsockname()[1])

    @property
    def t_us(self) -> int:
        return self.k * self.period_us

    def accept(self, timeout_s: float) -> None:
        self.listener.settimeout(timeout_s)
        conn, _ = self.listener.accept()
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.conn = conn

    def good_frames(self, t_us: int | None = None, with_state: bool = True) -> bytes:
        """The plant's HIL_STATE_QUATERNION (unless `with_state` is False) and HIL_SENSOR at t_us."""
        t = self.t_us if t_us is None else t_us
        x = self.plant.raw_state
        p, v, q, w = (x[0], x[1], x[2]), (x[3], x[4], x[5]), (x[6], x[7], x[8], x[9]), (x[10], x[11], x[12])
        f = self.plant.specific_force_frd()
        alt0 = self.sensors.config.home_alt_m
        out = b""
        if with_state:
            truth = self.sensors.truth(p, v, q, w, f)
            out += encode_hil_state_quaternion(self._next_seq(), SYSID, SIM_COMPID, t, *truth)
        out += encode_hil_sensor(self._next_seq(), SYSID, SIM_COMPID, t, *self.sensors.imu(q, w, f, alt0 - x[2]),
                                 HIL_SENSOR_FIELDS_UPDATED, 0)
        return out

    def _next_seq(self) -> int:
        s = self._seq
        self._seq = (s + 1) & 0xFF
        return s

    def send(self, data: bytes) -> None:
        assert self.conn is not None
        self.conn.sendall(data)

    def wait_answers(self, n: int, timeout_s: float = ANSWER_TIMEOUT_S) -> list[tuple[int, tuple[float, ...], int]]:
        """The next n actuator answers (fewer if the deadline passes or the fc hangs up)."""
        assert self.conn is not None
        got: list[tuple[int, tuple[float, ...], int]] = []
        deadline = time.monotonic() + timeout_s
        while len(got) < n:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not self.peer_alive():
                break
            if not select.select([self.conn], [], [], min(remaining, ALIVE_CHECK_S))[0]:
                continue
            data = self.conn.recv(65536)
            if not data:
                break
            for fr in self._parser.feed(data):
                if fr.msgid == MSG_ID_HIL_ACTUATOR_CONTROLS and fr.fields is not None:
                    got.append((fr.fields[0], tuple(fr.fields[1][:4]), fr.fields[2]))
        self.answers.extend(got)
        return got

    def period(self, with_state: bool = True) -> tuple[int, tuple[float, ...], int] | None:
        """One good lockstep period: frames at t, the answer, the plant stepped with its motors."""
        self.send(self.good_frames(with_state=with_state))
        got = self.wait_answers(1)
        if not got:
            return None
        motors = motors_from_controls(got[0][1], got[0][2])
        dt = self.period_us * 1e-6 / self._n_sub
        for _ in range(self._n_sub):
            self.plant.step(motors, dt)
        self.k += 1
        return got[0]

    def close(self) -> None:
        if self.conn is not None:
            self.conn.close()
        self.listener.close()


class SimTarget:
    """The fc process's parts (FcLoop over SimClient, TruthEstimator, GcsServer on a real GCS link) in a thread,
    a FakeSim feeding it and a legitimate GCS (sysid 255) on loopback."""

    def __init__(self, cfg: FcConfig | None = None):
        cfg = cfg or load_config()
        self.fc = FlightController(cfg)
        self.sim = FakeSim(cfg)
        self.est = TruthEstimator(self.fc.origin)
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
    def alive(self) -> bool:
        return self._thread.is_alive()

    @property
    def gcs_addr(self) -> tuple[str, int]:
        host, port = self.gcs_link.sock.getsockname()
        return str(host), int(port)

    def periods(self, n: int, with_state: bool = True) -> int:
        """n good periods; how many were answered (stops at the first that is not)."""
        for k in range(n):
            if self.sim.period(with_state) is None:
                return k
        return n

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
            if self.fc.mode is Mode.HOLD and not self.fc.landed and self.sim.plant.raw_state[2] < -2.0:
                return True
            if self.sim.period() is None:
                return False
        return False

    def statustexts(self) -> list[str]:
        self.gcs.read()
        return [m.text for m in self.gcs.inbox if m.get_type() == "STATUSTEXT"]

    def fingerprint(self) -> dict[str, str]:
        return fingerprint(self.fc, self.server)

    def state_error_m(self) -> float:
        """How far the fc's state is from the plant's truth [m] (inf without a state)."""
        st = self.est.state()
        if st is None:
            return math.inf
        x = self.sim.plant.raw_state
        return math.dist(st.p_ned_m, (x[0], x[1], x[2]))

    def close(self) -> None:
        self.loop.stop()
        self._thread.join(timeout=10.0)
        self.loop.sim.close()
        self.sim.close()
        self.gcs.close()
        self.gcs_link.close()
