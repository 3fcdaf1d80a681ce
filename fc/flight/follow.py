"""Follow-target's law, written once: target estimate, follow point, the goal that leads (PX4's FLW_TGT_*). Pure.

`Follower` turns the target's samples into the goal the APF flies to: a filtered estimate of the target's
position, velocity and acceleration (`TargetTracker`, time constant FLW_TGT_RS), the point FLW_TGT_DST from it
at the follow angle FLW_TGT_FA from its course (the orbit angle turns towards it at most at FLW_TGT_MAX_VEL /
FLW_TGT_DST rad/s, as PX4), FLW_TGT_HT above home (FLW_TGT_ALT_M 2D; terrain = home's ground, there is no
terrain estimate) or above the target (3D), and a reference-feasible shadow of that point whose acceleration is
fed forward to the reference generator (Goal.a_ff_ned_m_s2): the reference then has no lag on a moving or
turning target (its filter's 2 / w_r = 1 s trailed a circling one by 0.6-1.4 m), and at a corner the goal turns
at the bounded acceleration instead of overshooting.

The one thing to know: which offset applies to which target. A MAVLink FOLLOW_TARGET target (MAVSDK follow_me,
a person with a phone) is followed as PX4 follows it, at the FLW_TGT_* offset. The world stream's target is the
mission's capture target (the paper's "reach and follow", judged by the distance to the target itself), so it
is followed with `CAPTURE`, the zero offset in 3D; estimate, orbit and shadow are the same for both. Where
obstacles crowd the followed point (`stand_off`) the goal pulls harder and, short of clearance, stands off to
the nearest point on the free side.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from fc.config.tree import FollowConfig
from fc.contracts.geometry import wrap_pi
from fc.contracts.types import ZERO3, Obstacle, Vec3, fast_tuple

COURSE_MIN_SPEED_M_S = 0.5  # the target's course (for the follow angle) is kept below this horizontal speed
ACCEL_TAU_S = 0.1  # low-pass time constant of the target's acceleration estimate [s]
DT_MIN_S = 1e-4  # samples closer than this are skipped [s]
V_MAX_M_S = 20.0  # a velocity measured by position differences is bounded to this [m/s]
SHADOW_W_RAD_S = 4.0  # the shadow's natural frequency (critically damped) [rad/s] ...
SHADOW_RESET_M = 3.0  # ... and a follow point farther than this from it is a jump: the shadow restarts on it [m]
CROWD_M = 1.0  # an obstacle surface within this of the vehicle at the followed point crowds it [m] ...
CROWD_REL_SPEED_M_S = 0.2  # ... by an obstacle settled about it: moving with it within this [m/s] ...
CROWD_K_1_S = 1.0  # ... and the goal then pulls at this gain (the field's weight on repulsion is small there) [1/s]
STANDOFF_CLEARANCE_M = 0.15  # a crowded point with less clearance than this moves to the nearest that has it [m]
STANDOFF_STEP_M = 0.1  # stand-off search: radial step [m] ...
STANDOFF_MAX_M = 3.0  # ... up to this far from the followed point [m]
STANDOFF_BEARINGS = 24  # ... on this many bearings (15 deg)


class FollowOffset(NamedTuple):
    """Where to be relative to the target: distance [m], angle from its course [rad], height [m], mode."""

    distance_m: float
    angle_rad: float
    height_m: float
    alt_mode: str  # FollowAltMode
    max_vel_m_s: float


CAPTURE = FollowOffset(0.0, 0.0, 0.0, "3d", 0.0)  # on the target itself (the world stream's capture target)


def offset_of(cfg: FollowConfig) -> FollowOffset:
    """The FLW_TGT_* offset (a MAVLink FOLLOW_TARGET target)."""
    return FollowOffset(cfg.distance_m, math.radians(cfg.angle_deg), cfg.height_m, cfg.alt_mode, cfg.max_vel_m_s)


class TargetEstimate(NamedTuple):
    """The target's filtered position [m], velocity [m/s] and acceleration [m/s^2], NED."""

    p_ned_m: Vec3
    v_ned_m_s: Vec3
    a_ned_m_s2: Vec3


def _gain(dt_s: float, tau_s: float) -> float:
    """The discrete first-order low-pass gain over dt for the time constant tau (1 for tau 0)."""
    return 1.0 if tau_s <= 0.0 else 1.0 - math.exp(-dt_s / tau_s)


def _bounded(x: float, y: float, z: float, limit: float) -> Vec3:
    n2 = x * x + y * y + z * z
    if n2 > limit * limit:
        s = limit / math.sqrt(n2)
        return x * s, y * s, z * s
    return x, y, z


class TargetTracker:
    """The target's state from its samples: a predictive low-pass on position and velocity (time constant tau)
    and its acceleration as the bounded, low-passed rate of the filtered velocity.

    A sample without a velocity (FOLLOW_TARGET without the VEL bit) measures it by the position difference. The
    prediction uses the estimated velocity and acceleration, so the filter does not lag a steadily moving
    target. A gap longer than `gap_s` (the target-loss timeout, FT_LOSS_T) or time going back restarts it.
    """

    __slots__ = ("_a", "_p", "_p_raw", "_t", "_v")

    def __init__(self) -> None:
        self._t: float | None = None
        self._p: Vec3 = ZERO3
        self._v: Vec3 = ZERO3
        self._a: Vec3 = ZERO3
        self._p_raw: Vec3 = ZERO3

    @property
    def started(self) -> bool:
        return self._t is not None

    def reset(self) -> None:
        self._t = None

    def estimate(self) -> TargetEstimate:
        return fast_tuple(TargetEstimate, (self._p, self._v, self._a))

    def update(self, t_s: float, p: Vec3, v: Vec3 | None, tau_s: float, a_max_m_s2: float,
               gap_s: float = 1.0) -> None:
        """Take one sample at `t_s` [s] (its own clock): position [m], velocity [m/s] or None (unknown)."""
        t0 = self._t
        if t0 is None or not (t_s - t0 <= gap_s) or t_s < t0:
            self._t = t_s
            self._p = self._p_raw = p
            self._v = v if v is not None else ZERO3
            self._a = ZERO3
            return
        dt = t_s - t0
        if dt < DT_MIN_S:
            return
        (px, py, pz), (vx, vy, vz), (ax, ay, az) = self._p, self._v, self._a
        if v is None:
            r = self._p_raw
            mv = _bounded((p[0] - r[0]) / dt, (p[1] - r[1]) / dt, (p[2] - r[2]) / dt, V_MAX_M_S)
        else:
            mv = v
        # predict with the estimated motion, then correct towards the sample
        h = 0.5 * dt * dt
        qx, qy, qz = px + vx * dt + ax * h, py + vy * dt + ay * h, pz + vz * dt + az * h
        wx, wy, wz = vx + ax * dt, vy + ay * dt, vz + az * dt
        g = _gain(dt, tau_s)
        px, py, pz = qx + g * (p[0] - qx), qy + g * (p[1] - qy), qz + g * (p[2] - qz)
        nx, ny, nz = wx + g * (mv[0] - wx), wy + g * (mv[1] - wy), wz + g * (mv[2] - wz)
        # the rate of the filtered velocity, low-passed and bounded
        ga = _gain(dt, ACCEL_TAU_S)
        self._a = _bounded(ax + ga * ((nx - vx) / dt - ax), ay + ga * ((ny - vy) / dt - ay),
                           az + ga * ((nz - vz) / dt - az), a_max_m_s2)
        self._t = t_s
        self._p, self._p_raw = (px, py, pz), p
        self._v = (nx, ny, nz)


class Follower:
    """The follow goal from the target's samples: the follow point (orbit angle kept here) and its shadow.

    The shadow is a reference-feasible copy of the follow point: a critically damped second-order model
    (SHADOW_W_RAD_S) that tracks the point's position and velocity with its acceleration fed forward, its own
    acceleration bounded by the reference generator's. The goal is the shadow's state (p, v, a): on a steady
    motion it is the point itself, at a corner it turns at the bounded acceleration, so the vehicle, which
    follows (p, v, a) without lag, cuts the corner as fast as it can instead of overshooting it."""

    __slots__ = ("_course_rad", "_orbit_rad", "_shadow", "_source", "_stamp", "tracker")

    def __init__(self) -> None:
        self.tracker = TargetTracker()
        self._source = ""
        self._stamp: float | None = None
        self._orbit_rad: float | None = None
        self._course_rad = 0.0
        self._shadow: TargetEstimate | None = None

    def reset(self) -> None:
        """A new follow: forget the target (the next sample starts the estimate), the orbit angle and shadow."""
        self.tracker.reset()
        self._stamp = None
        self._orbit_rad = None
        self._shadow = None

    def sample(self, source: str, stamp_s: float, p: Vec3, v: Vec3 | None, cfg: FollowConfig,
               a_max_m_s2: float, gap_s: float = 1.0) -> None:
        """One look at the target from `source` stamped `stamp_s` [s]: a new stamp (or source) updates the estimate."""
        if source != self._source:
            self._source = source
            self.tracker.reset()
            self._shadow = None
        elif self._stamp is not None and stamp_s == self._stamp:
            return
        self._stamp = stamp_s
        self.tracker.update(stamp_s, p, v, cfg.responsiveness, a_max_m_s2, gap_s)

    def point(self, offset: FollowOffset, vehicle_ned_m: Vec3, home_d_m: float, dt_s: float,
              age_s: float) -> TargetEstimate:
        """The follow point (position [m], velocity [m/s], acceleration [m/s^2]) at `offset` from the target
        estimate `age_s` [s] old; the orbit angle turns towards the follow angle at FLW_TGT_MAX_VEL."""
        p, v, a = self.tracker.estimate()
        if age_s > 0.0:  # an old sample (MAVLink's, up to FT_LOSS_T): where it has gone since, at its velocity
            p = (p[0] + v[0] * age_s, p[1] + v[1] * age_s, p[2] + v[2] * age_s)
        tx = ty = 0.0
        gx, gy = p[0], p[1]
        dist = offset.distance_m
        if dist > 0.0:
            if math.hypot(v[0], v[1]) >= COURSE_MIN_SPEED_M_S:
                self._course_rad = math.atan2(v[1], v[0])
            orbit = self._orbit_rad
            if orbit is None:  # start at the vehicle's bearing from the target, and keep it until the target moves
                orbit = math.atan2(vehicle_ned_m[1] - p[1], vehicle_ned_m[0] - p[0])
                self._course_rad = wrap_pi(orbit - offset.angle_rad)
            err = wrap_pi(self._course_rad + offset.angle_rad - orbit)
            rate = offset.max_vel_m_s / dist
            step = rate * dt_s
            if abs(err) <= step:
                w = err / dt_s if dt_s > 0.0 else 0.0
                orbit = wrap_pi(orbit + err)
            else:
                w = math.copysign(rate, err)
                orbit = wrap_pi(orbit + math.copysign(step, err))
            self._orbit_rad = orbit
            c, s = math.cos(orbit), math.sin(orbit)
            gx, gy = p[0] + dist * c, p[1] + dist * s
            tx, ty = -s * w * dist, c * w * dist  # the orbit's tangential velocity
        if offset.alt_mode == "3d":
            gz, vz, az = p[2] - offset.height_m, v[2], a[2]
        else:  # 2D, terrain: a constant height above home's ground
            gz, vz, az = home_d_m - offset.height_m, 0.0, 0.0
        return fast_tuple(TargetEstimate, ((gx, gy, gz), (v[0] + tx, v[1] + ty, vz), (a[0], a[1], az)))

    def goal(self, offset: FollowOffset, vehicle_ned_m: Vec3, home_d_m: float, a_max_m_s2: float, dt_s: float,
             age_s: float = 0.0) -> TargetEstimate:
        """The goal: the shadow of the follow point, advanced by `dt_s` [s] (position, velocity, acceleration)."""
        (px, py, pz), (vx, vy, vz), (ax, ay, az) = self.point(offset, vehicle_ned_m, home_d_m, dt_s, age_s)
        sh = self._shadow
        if sh is not None:
            mx, my, mz = sh.p_ned_m
            dx, dy, dz = px - mx, py - my, pz - mz
        if sh is None or dx * dx + dy * dy + dz * dz > SHADOW_RESET_M * SHADOW_RESET_M:  # start, or a jump
            sh = self._shadow = fast_tuple(TargetEstimate, ((px, py, pz), (vx, vy, vz), (ax, ay, az)))
            return sh
        ux, uy, uz = sh.v_ned_m_s
        w = SHADOW_W_RAD_S
        w2, w2x = w * w, 2.0 * w
        ca = _bounded(ax + w2 * (px - mx) + w2x * (vx - ux), ay + w2 * (py - my) + w2x * (vy - uy),
                      az + w2 * (pz - mz) + w2x * (vz - uz), a_max_m_s2)
        ux, uy, uz = ux + ca[0] * dt_s, uy + ca[1] * dt_s, uz + ca[2] * dt_s
        sh = self._shadow = fast_tuple(TargetEstimate, ((mx + ux * dt_s, my + uy * dt_s, mz + uz * dt_s),
                                                        (ux, uy, uz), ca))
        return sh


def stand_off(p_ned_m: Vec3, v_ned_m_s: Vec3, obstacles: tuple[Obstacle, ...],
              r_uav_m: float) -> tuple[Vec3, bool]:
    """Where to follow a point moving at `v_ned_m_s` among `obstacles`, and whether they crowd it: an obstacle
    settled about it (moving with it, within CROWD_REL_SPEED_M_S) whose surface is within CROWD_M of the
    vehicle there (the goal then pulls at CROWD_K_1_S; a passing obstacle is the avoidance's alone). The point
    itself if the settled obstacles leave it STANDOFF_CLEARANCE_M, else the nearest point that they do (rings
    in the horizontal plane, up to STANDOFF_MAX_M; none: the point, the field copes)."""
    x0, y0, z0 = p_ned_m
    need = STANDOFF_CLEARANCE_M + r_uav_m
    crowd = CROWD_M + r_uav_m
    s2 = CROWD_REL_SPEED_M_S * CROWD_REL_SPEED_M_S
    settled: list[Obstacle] = []
    crowded = False
    for o in obstacles:
        c, w = o.p_ned_m, o.v_ned_m_s
        ux, uy, uz = w[0] - v_ned_m_s[0], w[1] - v_ned_m_s[1], w[2] - v_ned_m_s[2]
        if ux * ux + uy * uy + uz * uz > s2:
            continue
        lim = crowd + o.radius_m
        dx, dy, dz = x0 - c[0], y0 - c[1], z0 - c[2]
        if dx * dx + dy * dy + dz * dz < lim * lim:
            crowded = True
        settled.append(o)
    if not crowded:
        return p_ned_m, False

    def clear(x: float, y: float, z: float) -> bool:
        for o in settled:
            c = o.p_ned_m
            lim = need + o.radius_m
            dx, dy, dz = x - c[0], y - c[1], z - c[2]
            if dx * dx + dy * dy + dz * dz < lim * lim:
                return False
        return True

    if clear(x0, y0, z0):
        return p_ned_m, True
    r = STANDOFF_STEP_M
    while r <= STANDOFF_MAX_M + 1e-9:
        for k in range(STANDOFF_BEARINGS):
            b = 2.0 * math.pi * k / STANDOFF_BEARINGS
            x, y = x0 + r * math.cos(b), y0 + r * math.sin(b)
            if clear(x, y, z0):
                return (x, y, z0), True
        r += STANDOFF_STEP_M
    return p_ned_m, True
