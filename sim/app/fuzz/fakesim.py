"""The fuzzers' own simulator: the sim process's plant and sensors behind PX4's simulator API, with injection.

`FakeSim` serves one fc in lockstep exactly as `python -m sim` does: the same `SimServer` link, the same
`SimWorld` (sim.__main__: the plant, the seeded sensor models of sim/plant/sensors.py, HIL_STATE_QUATERNION,
HIL_GPS at the GPS rate and HIL_SENSOR each period, the same frames byte for byte), noisy by default (`noise`,
`seed`) so an fc on its EKF flies on what it flies on in SITL. It is driven in one of two ways:

- by its own daemon thread (`start()`; the fuzz campaign, sim.app.fuzz.campaign), which can in addition put
  hostile frames into the stream (`inject`: a frame builder, called with the period's sim time, sent just before
  that period's frames), make the state go stale (`stale = True`: every HIL_STATE_QUATERNION carries a NaN
  attitude and rates and no HIL_GPS is sent, so an fc on the truth and one on its EKF both lose it), make the
  IMU fail (`imu_nan = True`: HIL_SENSOR's accelerations are NaN) and `reset()` a fresh vehicle on the ground
  for a restarted fc; the wall time of each lockstep period is recorded while `recording` is set (the control
  period as the fc's loop lives it);
- or by the caller, one period at a time (`period()`, `send()`, `wait_answers()`; the hostile tests through
  sim.app.fuzz.sim_target), never both.
"""

from __future__ import annotations

import collections
import logging
import math
import threading
import time
from collections.abc import Callable

from fc.contracts.hil_codec import MSG_ID_HIL_SENSOR, HilStreamParser
from sim.__main__ import SimSetup, SimWorld, build_parser, build_world
from sim.app.fuzz.corpus import HilState
from sim.links.sim_link import MOTORS_OFF, SIM_COMPID, ActuatorInput, SimServer
from sim.plant.sensors import GpsSample, ImuSample, TruthSample

log = logging.getLogger("quadsitl.fuzz.sim")

FrameBuilder = Callable[[int, HilState], bytes]  # (sim time [us], the current good state) -> frame(s)
WAIT_SLICE_S = 0.2  # how long one wait for the fc blocks before the thread looks at its flags again
ANSWER_TIMEOUT_S = 5.0  # wall clock: an fc that has not answered by then has hung (a failure, not a wait)
ALIVE_CHECK_S = 0.05  # while waiting for an answer, check this often that the fc (peer_alive) still runs


class _Faulted:
    """The link's encoder with a fault: `stale`, the state gone stale whatever the fc flies on (HIL_STATE_QUATERNION
    carries a NaN attitude and rates, which the truth estimator rejects, and no HIL_GPS is sent: the EKF has lost
    its GPS); `imu_nan`, a failed IMU (HIL_SENSOR's accelerations are NaN)."""

    def __init__(self, link: SimServer, stale: bool, imu_nan: bool) -> None:
        self.link = link
        self.stale = stale
        self.imu_nan = imu_nan

    def encode(self, t_us: int, truth: TruthSample, gps: GpsSample | None, imu: ImuSample) -> bytes:
        if self.stale:
            truth = type(truth)((math.nan,) * 4, math.nan, math.nan, math.nan, *truth[4:])
            gps = None
        if self.imu_nan:
            imu = type(imu)(math.nan, math.nan, math.nan, *imu[3:])
        return self.link.encode(t_us, truth, gps, imu)


def hil_state(world: SimWorld) -> HilState:
    """The corpus's HilState of the plant now: the good values a hostile frame starts from."""
    x = world.plant.raw_state
    truth = world.sensors.truth((x[0], x[1], x[2]), (x[3], x[4], x[5]), (x[6], x[7], x[8], x[9]),
                                (x[10], x[11], x[12]), world.plant.specific_force_frd())
    return HilState(q_wxyz=tuple(truth[0]), rates_frd_rad_s=(truth[1], truth[2], truth[3]), lat_e7=truth[4],
                    lon_e7=truth[5], alt_mm=truth[6], v_ned_cm_s=(truth[7], truth[8], truth[9]))


def hil_sensor_times(data: bytes) -> list[int]:
    """The time_usec of every well-formed HIL_SENSOR with id 0 in `data` (each must be answered)."""
    return [f.fields[0] for f in HilStreamParser().feed(data)
            if f.msgid == MSG_ID_HIL_SENSOR and f.fields is not None and f.fields[-1] == 0]


class FakeSim:
    """The plant and a SimServer on `port` (0: a free one, see `port`), stepped in lockstep with the fc."""

    def __init__(self, port: int = 0, sysid: int = 1, *, noise: bool = True, seed: int = 0,
                 rate_hz: float = 500.0) -> None:
        argv = ["--port", str(port), "--lockstep", "--seed", str(seed), "--rate-hz", str(rate_hz)]
        self.setup = SimSetup(build_parser().parse_args([*argv, *([] if noise else ["--no-noise"])]))
        self.link = SimServer("127.0.0.1", port, sysid, SIM_COMPID)
        self.link.spin = None  # the machine is shared: block, never busy-poll
        self.world: SimWorld = build_world(self.setup)
        self.stale = False
        self.imu_nan = False
        self.recording = False
        self.periods_wall_s: list[float] = []
        self.injected = 0
        self.injected_bytes = 0
        self.last_answer_wall_s = time.monotonic()
        self.peer_alive: Callable[[], bool] = lambda: True  # False: the fc is gone, stop waiting for it
        self._last_frames = b""  # the last period's frames, injection aside (`probe`)
        self._queue: collections.deque[FrameBuilder] = collections.deque()
        self._lock = threading.Lock()
        self._reset = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="fuzz-sim", daemon=True)

    @property
    def port(self) -> int:
        return self.link.address[1]

    def start(self) -> None:
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)
        self.link.close()

    # ------------------------------------------------------------------ control (main thread)
    def inject(self, build: FrameBuilder) -> None:
        """Send build(t_us, state) before the frames of a coming period (one builder per period, in order)."""
        self._queue.append(build)

    def pending(self) -> int:
        return len(self._queue)

    def reset(self) -> None:
        """A fresh vehicle on the ground and a new connection for the next fc (after a crash)."""
        self._queue.clear()
        self.stale = self.imu_nan = False
        self._reset.set()

    def position_ned_m(self) -> tuple[float, float, float]:
        with self._lock:
            x = self.world.plant.raw_state
            return (x[0], x[1], x[2])

    def silent_for_s(self) -> float:
        """Wall time since the fc last answered (0 when no fc is connected)."""
        return time.monotonic() - self.last_answer_wall_s if self.link.connected else 0.0

    # ------------------------------------------------------------------ the frames
    def frames(self) -> bytes:
        """This period's frames (sim.__main__.SimWorld.frames, the state made stale if asked), with one injected
        frame first if one is queued."""
        w = self.world
        faulted = self.stale or self.imu_nan
        out = w.frames(_Faulted(self.link, self.stale, self.imu_nan) if faulted else self.link)  # type: ignore[arg-type]
        self._last_frames = out
        if self._queue:
            try:
                extra = self._queue.popleft()(w.t_us, hil_state(w))
            except Exception as exc:  # a builder that cannot pack its values: nothing sent
                log.debug("injected frame not built: %s", exc)
                extra = b""
            self.injected += 1
            self.injected_bytes += len(extra)
            out = extra + out
        return out

    def probe(self) -> bytes:
        """The last period's HIL_SENSOR again: off the fc's sim clock (its time is not after the last one's), so
        the fc refuses it without a step but answers it; its answer shows everything sent before was processed."""
        return next((f.raw for f in HilStreamParser().feed(self._last_frames) if f.msgid == MSG_ID_HIL_SENSOR), b"")

    # ------------------------------------------------------------------ driven by the caller
    def accept(self, timeout_s: float) -> None:
        if not self.link.accept(timeout_s):
            raise TimeoutError(f"no fc connected within {timeout_s} s")

    @property
    def t_us(self) -> int:
        """Sim time of the coming period [us]."""
        return self.world.t_us

    @property
    def period_us(self) -> int:
        return self.world.period_us

    def send(self, data: bytes) -> None:
        """Hostile bytes between two periods (SimServer.send: the answer awaited is that of the last HIL_SENSOR)."""
        self.link.send(data, self.world.t_us - self.world.period_us)

    def wait_answers(self, n: int, timeout_s: float = ANSWER_TIMEOUT_S) -> int:
        """Wait for the next n actuator messages; how many came (fewer if the deadline passes or the fc is gone)."""
        link = self.link
        start = link.stats.actuator_msgs
        deadline = time.monotonic() + timeout_s
        while link.stats.actuator_msgs - start < n:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not self.peer_alive() or not link.receive(min(remaining, ALIVE_CHECK_S)):
                break
        return link.stats.actuator_msgs - start

    def period(self) -> ActuatorInput | None:
        """One good lockstep period: this period's frames, the fc's answer, the plant stepped with its motors;
        None (nothing stepped) if the fc does not answer in ANSWER_TIMEOUT_S or is gone."""
        w, link = self.world, self.link
        if not link.send(self.frames(), w.t_us):
            return None
        deadline = time.monotonic() + ANSWER_TIMEOUT_S
        ans = None
        while ans is None and self.peer_alive() and link.connected and time.monotonic() < deadline:
            ans = link.wait_answer(min(deadline, time.monotonic() + ALIVE_CHECK_S))
        if ans is None:
            return None
        w.advance(ans.motors, ans.armed)
        return ans

    # ------------------------------------------------------------------ the thread
    def _run(self) -> None:
        link = self.link
        freewheel = True
        fw_deadline = time.monotonic()
        last_send = 0.0
        while not self._stop.is_set():
            if self._reset.is_set():
                self._reset.clear()
                link.disconnect("fc restarted by the campaign")
                with self._lock:
                    self.world = build_world(self.setup)
                freewheel = True
            if not link.connected:
                if not link.accept(WAIT_SLICE_S):
                    continue
                freewheel = True
                fw_deadline = time.monotonic()
                self.last_answer_wall_s = time.monotonic()
            frames = self.frames()
            now = time.monotonic()
            if not link.send(frames, self.world.t_us):
                continue
            if self.recording and last_send > 0.0:
                self.periods_wall_s.append(now - last_send)
            last_send = now
            if freewheel:
                fw_deadline += self.world.period_s
                while link.latest is None and link.connected and (rem := fw_deadline - time.monotonic()) > 0.0:
                    link.receive(rem)
                if not link.connected:
                    continue
                if link.latest is None:
                    with self._lock:
                        self.world.advance(MOTORS_OFF)
                    continue
                freewheel = False
            ans = None
            while ans is None and link.connected and not self._stop.is_set() and not self._reset.is_set():
                ans = link.wait_answer(time.monotonic() + WAIT_SLICE_S)
            if ans is None:
                continue
            self.last_answer_wall_s = time.monotonic()
            with self._lock:
                self.world.advance(ans.motors, ans.armed)
