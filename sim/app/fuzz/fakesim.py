"""The campaign's own simulator: the in-process plant behind PX4's simulator API, in a thread, with injection.

`FakeSim` serves one fc in lockstep exactly as `python -m sim` does (sim.links.sim_link.SimServer, the
plant and sensors of sim.__main__), and can in addition put hostile frames into the stream (`inject`: a
frame builder, called with the period's sim time, sent just before that period's frames) or make the state
go stale (`stale = True`: every HIL_STATE_QUATERNION carries a NaN attitude and rates). `reset()` puts a
fresh vehicle on the ground for a restarted fc. The wall time of each lockstep period is recorded while
`recording` is set (the control period as the fc's loop lives it).
"""

from __future__ import annotations

import collections
import logging
import math
import threading
import time
from collections.abc import Callable

from sim.__main__ import SimSetup, SimWorld, build_parser, build_world
from sim.app.fuzz.corpus import HilState
from sim.links.sim_link import MOTORS_OFF, SIM_COMPID, SimServer

log = logging.getLogger("quadsitl.fuzz.sim")

FrameBuilder = Callable[[int, HilState], bytes]  # (sim time [us], the current good state) -> frame(s)
WAIT_SLICE_S = 0.2  # how long one wait for the fc blocks before the thread looks at its flags again


class FakeSim:
    """The plant and a SimServer on `port`, stepped by a daemon thread in lockstep with the fc."""

    def __init__(self, port: int, sysid: int = 1) -> None:
        self.setup = SimSetup(build_parser().parse_args(["--port", str(port), "--no-noise", "--lockstep"]))
        self.link = SimServer("127.0.0.1", port, sysid, SIM_COMPID)
        self.link.spin = None  # the machine is shared: block, never busy-poll
        self.world: SimWorld = build_world(self.setup)
        self.stale = False
        self.recording = False
        self.periods_wall_s: list[float] = []
        self.injected = 0
        self.injected_bytes = 0
        self.last_answer_wall_s = time.monotonic()
        self._queue: collections.deque[FrameBuilder] = collections.deque()
        self._lock = threading.Lock()
        self._reset = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="fuzz-sim", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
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
        self.stale = False
        self._reset.set()

    def position_ned_m(self) -> tuple[float, float, float]:
        with self._lock:
            x = self.world.plant.raw_state
            return (x[0], x[1], x[2])

    def silent_for_s(self) -> float:
        """Wall time since the fc last answered (0 when no fc is connected)."""
        return time.monotonic() - self.last_answer_wall_s if self.link.connected else 0.0

    # ------------------------------------------------------------------ the thread
    def _state_now(self) -> HilState:
        x = self.world.plant.raw_state
        sensors = self.world.sensors
        truth = sensors.truth((x[0], x[1], x[2]), (x[3], x[4], x[5]), (x[6], x[7], x[8], x[9]), (x[10], x[11], x[12]),
                              self.world.plant.specific_force_frd())
        return HilState(q_wxyz=tuple(truth[0]), rates_frd_rad_s=(truth[1], truth[2], truth[3]), lat_e7=truth[4],
                        lon_e7=truth[5], alt_mm=truth[6], v_ned_cm_s=(truth[7], truth[8], truth[9]))

    def _frames(self) -> bytes:
        """This period's frames as sim.__main__.SimWorld.frames builds them, the state made stale if asked, and
        one injected frame first if one is queued."""
        w, link = self.world, self.link
        x = w.plant.raw_state
        p, v, q, om = (x[0], x[1], x[2]), (x[3], x[4], x[5]), (x[6], x[7], x[8], x[9]), (x[10], x[11], x[12])
        f = w.plant.specific_force_frd()
        t_us = w.t_us
        gp = w.sensors.gps_period_us
        gps = w.sensors.gps(p, v) if t_us // gp != (t_us - w.period_us) // gp else None
        truth = w.sensors.truth(p, v, q, om, f)
        if self.stale:
            truth = type(truth)((math.nan,) * 4, math.nan, math.nan, math.nan, *truth[4:])
        out = link.encode(t_us, truth, gps, w.sensors.imu(q, om, f, w.sensors.config.home_alt_m - x[2]))
        if self._queue:
            try:
                extra = self._queue.popleft()(t_us, self._state_now())
            except Exception as exc:  # a builder that cannot pack its values: nothing sent
                log.debug("injected frame not built: %s", exc)
                extra = b""
            self.injected += 1
            self.injected_bytes += len(extra)
            out = extra + out
        return out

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
            frames = self._frames()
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
