"""External disturbances of the plant: force/torque steps, sinusoids, mean wind, 1-cos gusts, seeded turbulence. Pure.

`Disturbance(cfg).update(t_s)` takes ABSOLUTE sim time (a sinusoid is A sin(omega t + phase) of the sim
time); the schema and an example are in sim/README.md.
"""

from __future__ import annotations

import math
import random
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from fc.contracts.schema import ConfigError, num
from fc.contracts.types import ZERO3, Vec3

_INF = math.inf


def _check_interval(start_s: float, end_s: float | None) -> None:
    if end_s is not None and not end_s > start_s:
        raise ConfigError(f"end_s: must be > start_s ({start_s}), got {end_s}")


@dataclass(frozen=True, slots=True)
class ForceTorqueStep:
    """A constant force and torque for start_s <= t < end_s."""

    start_s: float = num(0.0, lo=0.0, unit="s")
    end_s: float | None = num(None, lo=0.0, unit="s", doc="null: forever")
    force_ned_n: Vec3 = num(ZERO3, unit="N", doc="force on the centre of mass, NED")
    torque_frd_nm: Vec3 = num(ZERO3, unit="N m", doc="torque about the centre of mass, FRD")

    def validate(self) -> None:
        _check_interval(self.start_s, self.end_s)


@dataclass(frozen=True, slots=True)
class Sinusoid:
    """Per component A sin(omega t + phase) (t = sim time) for start_s <= t < end_s."""

    start_s: float = num(0.0, lo=0.0, unit="s")
    end_s: float | None = num(None, lo=0.0, unit="s", doc="null: forever")
    force_amplitude_ned_n: Vec3 = num(ZERO3, unit="N")
    force_omega_rad_s: Vec3 = num(ZERO3, unit="rad/s")
    force_phase_rad: Vec3 = num(ZERO3, unit="rad")
    torque_amplitude_frd_nm: Vec3 = num(ZERO3, unit="N m")
    torque_omega_rad_s: Vec3 = num(ZERO3, unit="rad/s")
    torque_phase_rad: Vec3 = num(ZERO3, unit="rad")

    def validate(self) -> None:
        _check_interval(self.start_s, self.end_s)


@dataclass(frozen=True, slots=True)
class Gust:
    """A 1-cos gust: A (1 - cos(2 pi (t - start_s)/duration_s))/2 for start_s <= t <= start_s + duration_s."""

    start_s: float = num(0.0, lo=0.0, unit="s")
    duration_s: float = num(1.0, lo=0.0, lo_open=True, unit="s")
    amplitude_ned_m_s: Vec3 = num(ZERO3, unit="m/s", doc="peak wind added, NED")


@dataclass(frozen=True, slots=True)
class WindConfig:
    """Wind velocity = mean + gusts + turbulence (isotropic first-order Gauss-Markov, stationary from t = 0)."""

    mean_ned_m_s: Vec3 = num(ZERO3, unit="m/s")
    gusts: tuple[Gust, ...] = ()
    turbulence_m_s: float = num(0.0, lo=0.0, hi=20.0, unit="m/s", doc="standard deviation per axis")
    turbulence_tau_s: float = num(2.0, lo=0.0, lo_open=True, unit="s", doc="correlation time constant")
    seed: int = num(0, lo=0, doc="turbulence random seed")


@dataclass(frozen=True, slots=True)
class DisturbanceConfig:
    """Everything that pushes the vehicle besides gravity and its rotors (`disturbance:` in a mission)."""

    steps: tuple[ForceTorqueStep, ...] = ()
    sinusoids: tuple[Sinusoid, ...] = ()
    wind: WindConfig = field(default_factory=WindConfig)

    def validate(self) -> None:
        for i, st in enumerate(self.steps):
            try:
                st.validate()
            except ConfigError as exc:
                raise ConfigError(f"steps[{i}].{exc}") from exc
        for i, sn in enumerate(self.sinusoids):
            try:
                sn.validate()
            except ConfigError as exc:
                raise ConfigError(f"sinusoids[{i}].{exc}") from exc

    @property
    def is_none(self) -> bool:
        """True if this config never produces any force, torque or wind."""
        w = self.wind
        return (not self.steps and not self.sinusoids and w.mean_ned_m_s == ZERO3 and not w.gusts
                and w.turbulence_m_s == 0.0)


class Disturbance:
    """Evaluates a DisturbanceConfig over time; deterministic for a given seed and sequence of update times."""

    __slots__ = ("_cfg", "_constant_wind", "_gusts", "_mean", "_rng", "_sigma", "_sins", "_steps", "_t_last",
                 "_tau", "_turb")

    def __init__(self, cfg: DisturbanceConfig) -> None:
        cfg.validate()
        self._cfg = cfg
        self._steps = tuple(
            tuple(float(c) for c in (s.start_s, _INF if s.end_s is None else s.end_s, *s.force_ned_n,
                                     *s.torque_frd_nm))
            for s in cfg.steps
        )
        # per sinusoid: (start, end, force (A, omega, phase) x 3, torque (A, omega, phase) x 3)
        self._sins = tuple(
            tuple(float(c) for c in (
                sn.start_s, _INF if sn.end_s is None else sn.end_s,
                *(c for i in range(3) for c in (sn.force_amplitude_ned_n[i], sn.force_omega_rad_s[i],
                                                sn.force_phase_rad[i])),
                *(c for i in range(3) for c in (sn.torque_amplitude_frd_nm[i], sn.torque_omega_rad_s[i],
                                                sn.torque_phase_rad[i]))))
            for sn in cfg.sinusoids
        )
        w = cfg.wind
        mean = (float(w.mean_ned_m_s[0]), float(w.mean_ned_m_s[1]), float(w.mean_ned_m_s[2]))
        self._mean = ZERO3 if mean == ZERO3 else mean
        self._gusts = tuple((float(g.start_s), float(g.duration_s), tuple(float(c) for c in g.amplitude_ned_m_s))
                            for g in w.gusts)
        self._sigma = float(w.turbulence_m_s)
        self._tau = float(w.turbulence_tau_s)
        self._rng = random.Random(w.seed)
        self._constant_wind = not self._gusts and self._sigma == 0.0
        self._t_last: float | None = None
        self._turb: list[float] = [0.0, 0.0, 0.0]

    @property
    def config(self) -> DisturbanceConfig:
        return self._cfg

    @property
    def turbulence_ned_m_s(self) -> Vec3:
        """Current turbulence component of the wind [m/s] NED (as of the last update)."""
        return (self._turb[0], self._turb[1], self._turb[2])

    def update(self, t_s: float) -> tuple[Vec3, Vec3, Vec3]:
        """(force [N] NED, torque [N m] FRD, wind [m/s] NED) at sim time t_s [s].

        Turbulence advances by the time elapsed since the previous call (exact discretisation of
        dx = -x/tau dt + sigma sqrt(2/tau) dW); a call at the same or an earlier time holds it.
        """
        fn = fe = fd = tx = ty = tz = 0.0
        active = False  # zero force and torque are returned as the ZERO3 constant (the plant's fast path)
        for start, end, sfn, sfe, sfd, stx, sty, stz in self._steps:
            if start <= t_s < end:
                active = True
                fn += sfn
                fe += sfe
                fd += sfd
                tx += stx
                ty += sty
                tz += stz
        if self._sins:
            sin = math.sin
            for start, end, a0, w0, p0, a1, w1, p1, a2, w2, p2, a3, w3, p3, a4, w4, p4, a5, w5, p5 in self._sins:
                if start <= t_s < end:
                    active = True
                    fn += a0 * sin(w0 * t_s + p0)
                    fe += a1 * sin(w1 * t_s + p1)
                    fd += a2 * sin(w2 * t_s + p2)
                    tx += a3 * sin(w3 * t_s + p3)
                    ty += a4 * sin(w4 * t_s + p4)
                    tz += a5 * sin(w5 * t_s + p5)
        force, torque = ((fn, fe, fd), (tx, ty, tz)) if active else (ZERO3, ZERO3)
        if self._constant_wind:
            return force, torque, self._mean
        wn, we, wd = self._mean
        for start, duration, (gn, ge, gd) in self._gusts:
            tau = t_s - start
            if 0.0 <= tau <= duration:
                k = 0.5 * (1.0 - math.cos(2.0 * math.pi * tau / duration))
                wn += k * gn
                we += k * ge
                wd += k * gd
        if self._sigma > 0.0:
            self._advance_turbulence(t_s)
            tb = self._turb
            wn += tb[0]
            we += tb[1]
            wd += tb[2]
        return force, torque, (wn, we, wd)

    def _advance_turbulence(self, t_s: float) -> None:
        sigma = self._sigma
        gauss = self._rng.gauss
        tb = self._turb
        if self._t_last is None:
            for i in range(3):  # start in the stationary distribution
                tb[i] = sigma * gauss(0.0, 1.0)
            self._t_last = t_s
            return
        dt = t_s - self._t_last
        if dt <= 0.0:
            return
        phi = math.exp(-dt / self._tau)
        kick = sigma * math.sqrt(1.0 - phi * phi)
        for i in range(3):
            tb[i] = phi * tb[i] + kick * gauss(0.0, 1.0)
        self._t_last = t_s


def add_wind(raw: Mapping[str, Any], mean_ned_m_s: Vec3, gust: Gust | None, turbulence_m_s: float,
             seed: int) -> dict[str, Any]:
    """A raw `disturbance:` mapping (as a mission holds it) with wind added: the mean summed, the gust appended,
    the turbulence's standard deviation combined in quadrature with the mission's, the turbulence seed `seed`.

    A campaign's wind variation; the result validates as a DisturbanceConfig wherever `raw` did.
    """
    out = dict(raw)
    wind = dict(out.get("wind") or {})
    m0 = wind.get("mean_ned_m_s", ZERO3)
    wind["mean_ned_m_s"] = [float(a) + b for a, b in zip(m0, mean_ned_m_s)]
    gusts = [dict(g) for g in wind.get("gusts") or ()]
    if gust is not None:
        gusts.append({"start_s": gust.start_s, "duration_s": gust.duration_s,
                      "amplitude_ned_m_s": list(gust.amplitude_ned_m_s)})
    wind["gusts"] = gusts
    wind["turbulence_m_s"] = math.hypot(float(wind.get("turbulence_m_s", 0.0)), turbulence_m_s)
    wind["seed"] = seed
    out["wind"] = wind
    return out
