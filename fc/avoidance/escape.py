"""`LocalMinimumEscape`: the local-minimum detectors of control.md 4.2 and the timed escape to a sub-goal.

Its state is a few timers; a clock going backwards restarts them. The escape count survives until `reset`.
"""

from __future__ import annotations

import logging
import math

from fc.avoidance.config import ApfConfig
from fc.avoidance.terms import unit_e3_cross
from fc.contracts.types import Vec3

log = logging.getLogger(__name__)


class LocalMinimumEscape:
    """Stall and no-progress detectors, then an escape towards a latched sub-goal right of the goal line.

    Stall: |v| < lm_speed with |p - p_T| > lm_dist for lm_stall_s. No progress (only while |p - p_T| > rho_0):
    an anchor (t, |p - p_T|) is moved whenever the distance has shrunk by lm_progress_m since it; lm_window_s
    without that is a detection. A detection starts an escape of escape_s towards
    p + escape_offset_m unit(e3 x (p_T - p)); both detectors restart after it. `enabled` False: never detects.
    """

    __slots__ = ("_cfg", "_escape_until", "_last_t", "_prog_d", "_prog_t", "_stall_since", "enabled", "escapes",
                 "subgoal")

    def __init__(self, cfg: ApfConfig, *, enabled: bool) -> None:
        self._cfg = cfg
        self.enabled = enabled
        self.escapes = 0  # detections since construction or `reset`
        self.subgoal: Vec3 | None = None  # the escape's target [m] NED while one runs
        self._last_t: float | None = None
        self._escape_until: float | None = None
        self._stall_since: float | None = None
        self._prog_t: float | None = None
        self._prog_d = 0.0

    def reset(self) -> None:
        """Forget the timers, the escape and the escape count."""
        self.escapes = 0
        self._last_t = None
        self._reset_timers()

    def _reset_timers(self) -> None:
        self._escape_until = None
        self.subgoal = None
        self._stall_since = None
        self._prog_t = None

    def update(self, t: float, px: float, py: float, pz: float, vx: float, vy: float, vz: float,
               goal: Vec3 | None) -> bool:
        """Run the detectors at time t [s] for the vehicle at p [m] moving at v [m/s] towards `goal` [m]
        (None: no goal, nothing to detect); True while an escape runs (starting one when detected).
        Called on every planner update: a time going backwards restarts the timers."""
        if self._last_t is not None and t < self._last_t:
            self._reset_timers()
        self._last_t = t
        if goal is None or not self.enabled:
            return False
        c = self._cfg
        if self._escape_until is not None:
            if t < self._escape_until:
                return True
            self._reset_timers()
        ex, ey, ez = goal[0] - px, goal[1] - py, goal[2] - pz
        dist = math.sqrt(ex * ex + ey * ey + ez * ez)
        detected = False
        if vx * vx + vy * vy + vz * vz < c.lm_speed_m_s * c.lm_speed_m_s and dist > c.lm_dist_m:
            if self._stall_since is None:
                self._stall_since = t
            elif t - self._stall_since >= c.lm_stall_s:
                detected = True
        else:
            self._stall_since = None
        if dist > c.rho_0_m:
            if self._prog_t is None or dist < self._prog_d - c.lm_progress_m:
                self._prog_t, self._prog_d = t, dist
            elif t - self._prog_t >= c.lm_window_s:
                detected = True
        else:
            self._prog_t = None
        if not detected:
            return False
        self._reset_timers()
        sx, sy, _ = unit_e3_cross(ex, ey)
        self.subgoal = (px + c.escape_offset_m * sx, py + c.escape_offset_m * sy, pz)
        self._escape_until = t + c.escape_s
        self.escapes += 1
        log.info("apf: local minimum at t=%.2f s (escape %d), sub-goal %s", t, self.escapes, self.subgoal)
        return True
