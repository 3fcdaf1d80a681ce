"""The paper-comparison scenarios S1-S3, their runs in the in-process simulator, and the metrics. Pure.

control.md 3; the scenario definitions and the metric choices are in sim/README.md.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from fc.config.tree import FcConfig, load_config
from fc.contracts.estimate_error import EstimateError
from fc.contracts.geometry import euler_from_quat, quat_from_euler
from fc.contracts.names import CONTROLLERS
from fc.contracts.schema import from_dict
from fc.contracts.types import Reference, VehicleModel, VehicleState
from fc.control.cascade import Cascade
from fc.estimation.ekf import Ekf, EkfFeed
from fc.estimation.estimator import HomeOrigin
from sim.app.simulate import feed_sensor_frame
from sim.plant.disturbances import Disturbance, DisturbanceConfig
from sim.plant.inprocess import InProcessSim
from sim.plant.params import load_profile
from sim.plant.plant import Plant
from sim.plant.sensors import SensorConfig, Sensors

SCENARIOS = ("S1", "S2", "S3")
CHANNELS = ("x", "y", "z", "roll", "pitch", "yaw")
ANGLES = ("roll", "pitch", "yaw")
P0_NED_M = (0.0, 0.0, -10.0)
ETA0_RAD = (0.2, 0.2, -0.3)
_PAPER_MASS_KG = 3.23
_PAPER_INERTIA = (0.11, 0.19, 0.013)

# The paper's reported numbers (Figs 1-12, Table 3 and the text), for the side-by-side table.
PAPER: dict[str, Any] = {
    "st_smc": {
        "surface_convergence_s": "all < 0.8 (Figs 1-2)",
        "attitude_convergence_s": "all < 2 (Fig 5)",
        "overshoot_pct": "< 5 (Fig 5)",
        "control": "no chattering, converge in about 2 s (Figs 3-4)",
    },
    "nt_st_smc": {
        "surface_convergence_s": {"x": 0.09, "y": 0.0145, "z": 0.02, "roll": 0.45, "pitch": 0.23, "yaw": 0.051},
        "reaching_time_table3_s": {"x": 0.4, "y": 1.0, "z": 0.0, "roll": 1.0, "pitch": 0.701, "yaw": 2.0},
        "attitude_convergence_s": {"roll": 1.0, "pitch": 0.7, "yaw": 1.5},
        "control": "no chattering (Figs 9-10)",
    },
    "nt_over_st": "NT convergence about 5 % shorter; smaller disturbance effect (text)",
}


@dataclass(frozen=True, slots=True)
class Scenario:
    """One comparison run: duration, reference trajectory and disturbance (paper vehicle units)."""

    name: str
    duration_s: float
    reference: Callable[[float], Reference]
    disturbance: dict[str, Any]
    attitude_only: bool = False


def _hold(_t: float) -> Reference:
    return Reference(P0_NED_M, roll_pitch_rad=(0.0, 0.0))


def spiral(t: float, radius_m: float = 1.0, w_rad_s: float = 0.5, vz_m_s: float = 0.1) -> Reference:
    """S2's climbing spiral, counter-clockwise seen from above, with analytic feed-forward."""
    c, s = math.cos(w_rad_s * t), math.sin(w_rad_s * t)
    rw, rw2 = radius_m * w_rad_s, radius_m * w_rad_s * w_rad_s
    return Reference(
        (radius_m * c, -radius_m * s, -(11.0 + vz_m_s * t)),
        (-rw * s, -rw * c, -vz_m_s),
        (-rw2 * c, rw2 * s, 0.0),
    )


S3_DISTURBANCE: dict[str, Any] = {
    "steps": [{"start_s": 10.0, "end_s": 15.0, "force_ned_n": [1.0, -1.0, -1.5], "torque_frd_nm": [0.1, -0.1, -0.02]}],
    "sinusoids": [{
        "start_s": 20.0,
        "force_amplitude_ned_n": [0.5, 0.5, 0.5],
        "force_omega_rad_s": [0.8, 0.8, 1.2],
        "force_phase_rad": [0.0, -math.pi / 2, math.pi],
        "torque_amplitude_frd_nm": [0.05, 0.05, 0.01],
        "torque_omega_rad_s": [2.0, 2.0, 3.0],
        "torque_phase_rad": [0.0, -math.pi / 2, math.pi],
    }],
}


def scenario(name: str) -> Scenario:
    """S1, S2 or S3 (control.md 3)."""
    if name == "S1":
        return Scenario("S1", 5.0, _hold, {}, attitude_only=True)
    if name == "S2":
        return Scenario("S2", 30.0, spiral, {})
    if name == "S3":
        return Scenario("S3", 30.0, spiral, S3_DISTURBANCE)
    raise ValueError(f"unknown scenario {name!r} (choose from {', '.join(SCENARIOS)})")


def scale_disturbance(data: dict[str, Any], model: VehicleModel) -> dict[str, Any]:
    """Scale forces by m / m_paper and torques per axis by I / I_paper (control.md 1.2)."""
    km = model.mass_kg / _PAPER_MASS_KG
    ki = [i / i0 for i, i0 in zip(model.inertia_kg_m2, _PAPER_INERTIA)]

    def scaled(items: list[dict[str, Any]], key_f: str, key_t: str) -> list[dict[str, Any]]:
        out = []
        for it in items:
            it = dict(it)
            it[key_f] = [km * f for f in it[key_f]]
            it[key_t] = [k * t for k, t in zip(ki, it[key_t])]
            out.append(it)
        return out

    out = dict(data)
    if "steps" in out:
        out["steps"] = scaled(out["steps"], "force_ned_n", "torque_frd_nm")
    if "sinusoids" in out:
        out["sinusoids"] = scaled(out["sinusoids"], "force_amplitude_ned_n", "torque_amplitude_frd_nm")
    return out


@dataclass
class Trace:
    """Per-control-step log of one run (numpy arrays after `finish`)."""

    t: Any
    p: Any
    p_d: Any
    eta: Any
    eta_cmd: Any
    s: Any
    u: Any
    saturated: Any


@dataclass(slots=True)
class Rig:
    """A cascade flying the in-process plant with references given directly (no modes, no avoidance), on the
    truth or, with `feed`, on the onboard EKF fed the sim's sensor models (started at the initial state: the
    scenarios begin in the air, with no ground to align on); `error` then holds its error against the truth."""

    cascade: Cascade
    sim: InProcessSim
    feed: EkfFeed | None = None  # the fc's own path to the EKF (None: the truth)
    error: EstimateError = dataclasses.field(default_factory=EstimateError)

    def flown_state(self) -> VehicleState:
        truth = self.sim.state()
        feed = self.feed
        if feed is None:
            return truth
        feed_sensor_frame(feed, self.sim)
        st = feed.ekf.state()
        assert st is not None  # started valid; a filter that fails in a scenario is a bug to see
        self.error.add(truth.p_ned_m, truth.v_ned_m_s, truth.q_wxyz, st.p_ned_m, st.v_ned_m_s, st.q_wxyz)
        return st

    def step(self, ref: Reference) -> Any:
        out = self.cascade.step(self.flown_state(), ref)
        self.sim.advance(out)
        return out


def build_sim(sc: Scenario, controller: str, inner_loop: str, profile: str = "paper",
              fc_overrides: dict[str, Any] | None = None, physics_hz: float = 1000.0,
              estimator: str = "truth") -> Rig:
    """The cascade (model = the plant's profile) and the plant at the scenario's initial condition; with
    estimator "ekf", the sim's sensors (seed 0) and the EKF started at that condition."""
    model = load_profile(profile)
    overrides = {"controller": controller, "inner_loop": inner_loop, **(fc_overrides or {})}
    cfg: FcConfig = load_config(overrides=overrides)
    cfg = dataclasses.replace(cfg, model=model)
    dist = from_dict(DisturbanceConfig, scale_disturbance(sc.disturbance, model), source=f"scenario {sc.name}")
    plant = Plant(
        model,
        Disturbance(dist),
        p_ned_m=P0_NED_M,
        q_wxyz=quat_from_euler(*ETA0_RAD),
        omega_rad_s=(model.omega_hover_rad_s,) * 4,
    )
    if estimator == "truth":
        sim = InProcessSim(plant, control_hz=cfg.control_rate_hz, physics_hz=physics_hz, ideal=inner_loop == "ideal")
        return Rig(Cascade(cfg), sim)
    sensors = Sensors(SensorConfig(), cfg.control_rate_hz)
    sim = InProcessSim(plant, control_hz=cfg.control_rate_hz, physics_hz=physics_hz, ideal=inner_loop == "ideal",
                       sensors=sensors)
    sc_ = sensors.config
    ekf = Ekf(cfg.ekf, HomeOrigin(sc_.home_lat_deg, sc_.home_lon_deg, sc_.home_alt_m), cfg.control_rate_hz)
    st = plant.state()
    ekf.start_at(0, st.p_ned_m, st.v_ned_m_s, st.q_wxyz)
    # no flight controller here: nobody reads the status; the config is fixed for the run
    return Rig(Cascade(cfg), sim, EkfFeed(ekf, lambda: cfg.ekf, lambda _status: None))


def run(sc: Scenario, controller: str, inner_loop: str = "physical", profile: str = "paper",
        fc_overrides: dict[str, Any] | None = None, physics_hz: float = 1000.0, estimator: str = "truth",
        rig_out: list[Rig] | None = None) -> Trace:
    """Fly one scenario and return its trace (the TRUE states; `rig_out` receives the rig, for its estimate
    error)."""
    rig = build_sim(sc, controller, inner_loop, profile, fc_overrides, physics_hz, estimator)
    if rig_out is not None:
        rig_out.append(rig)
    dt = rig.sim.control_dt_s
    n = round(sc.duration_s / dt)
    t_l, p_l, pd_l, eta_l, cmd_l, s_l, u_l, sat_l = [], [], [], [], [], [], [], []
    for k in range(n):
        t = k * dt
        ref = sc.reference(t)
        st = rig.sim.state()
        out = rig.step(ref)
        t_l.append(t)
        p_l.append(st.p_ned_m)
        pd_l.append(ref.p_ned_m)
        eta_l.append(euler_from_quat(st.q_wxyz))
        cmd_l.append(out.status.eta_cmd_rad)
        s_l.append(out.status.s)
        u_l.append(out.status.u)
        sat_l.append(out.status.saturated)
    a = np.asarray
    return Trace(a(t_l), a(p_l), a(pd_l), a(eta_l), a(cmd_l), a(s_l), a(u_l), a(sat_l))


def t_conv(t: Any, y: Any, floor: float, window_s: float = 10.0) -> float:
    """Last time in the first `window_s` at which |y| > max(2 % of max|y|, floor); 0 if never."""
    m = t <= window_s
    ay = np.abs(y[m])
    if ay.size == 0:
        return 0.0
    band = max(0.02 * float(ay.max()), floor)
    idx = np.nonzero(ay > band)[0]
    return float(t[m][idx[-1]]) if idx.size else 0.0


def overshoot_pct(y: Any) -> float:
    """Largest excursion of y opposite to y(0), in % of |y(0)|."""
    y0 = float(y[0])
    if abs(y0) < 1e-9:
        return 0.0
    opposite = -np.sign(y0) * y
    return float(max(0.0, opposite.max()) / abs(y0) * 100.0)


def _rms(x: Any) -> float | None:
    return float(np.sqrt(np.mean(x * x))) if x.size else None


def metrics(sc: Scenario, tr: Trace) -> dict[str, Any]:
    """The metric object M of interfaces.md 1 for one run."""
    err = tr.p - tr.p_d
    enorm = np.linalg.norm(err, axis=1)
    eatt = tr.eta - tr.eta_cmd
    eatt[:, 2] = (eatt[:, 2] + math.pi) % (2 * math.pi) - math.pi
    surf = {}
    for i, ch in enumerate(CHANNELS):
        off = sc.attitude_only and ch in ("x", "y")
        surf[ch] = None if off else t_conv(tr.t, tr.s[:, i], 0.02)
    if sc.attitude_only:
        pos_rms = _rms(err[:, 2])
    else:
        pos_rms = _rms(enorm[tr.t >= 10.0])
    dist = sc.name == "S3"
    peak = float(enorm[(tr.t >= 10.0) & (tr.t < 15.0)].max()) if dist else None
    post = _rms(enorm[tr.t >= 20.0]) if dist else None
    tv = np.abs(np.diff(tr.u, axis=0)).sum(axis=0) / sc.duration_s
    return {
        "surface_convergence_s": surf,
        "attitude_convergence_s": {a: t_conv(tr.t, eatt[:, i], 0.01) for i, a in enumerate(ANGLES)},
        "overshoot_pct": {a: overshoot_pct(eatt[:, i]) for i, a in enumerate(ANGLES)},
        "position_rms_m": pos_rms,
        "disturbance_peak_m": peak,
        "post_disturbance_rms_m": post,
        "control_tv_per_s": {f"U{i + 1}": float(tv[i]) for i in range(4)},
        "saturated_fraction": float(np.mean(tr.saturated)),
    }


def _ratio(a: Any, b: Any) -> Any:
    """a / b through nested dicts: None where either is None, or b is 0 and a is not (0 / 0 is 1)."""
    if isinstance(a, dict):
        return {k: _ratio(a[k], b[k]) for k in a}
    if a is None or b is None:
        return None
    if b == 0.0:
        return None if a != 0.0 else 1.0
    return a / b


def compare_result(name: str, inner_loop: str, profile: str, ms: dict[str, dict[str, Any]],
                   estimator: str = "truth", errors: dict[str, dict[str, float]] | None = None) -> dict[str, Any]:
    """The compare JSON object of interfaces.md 1 from both controllers' `metrics` (keys st_smc, nt_st_smc),
    with interfaces.md 8's `estimator` and, per controller, the estimate's `estimate_error` (zeros on truth)."""
    zero = EstimateError().result()
    return {
        "scenario": name,
        "inner_loop": inner_loop,
        "profile": profile,
        "estimator": estimator,
        "paper": PAPER,
        "controllers": {c: ms[c] for c in CONTROLLERS},
        "nt_over_st": _ratio(ms["nt_st_smc"], ms["st_smc"]),
        "estimate_error": {c: (errors or {}).get(c, zero) for c in CONTROLLERS},
    }


def compare(name: str, inner_loop: str = "physical", profile: str = "paper",
            estimator: str = "truth") -> dict[str, Any]:
    """The compare JSON object of interfaces.md 1: both controllers on one scenario, the paper beside; flown on
    `estimator` (truth: the paper's full state feedback; ekf: the onboard EKF on the sim's sensors)."""
    sc = scenario(name)
    ms: dict[str, dict[str, Any]] = {}
    errors: dict[str, dict[str, float]] = {}
    for c in CONTROLLERS:
        rigs: list[Rig] = []
        ms[c] = metrics(sc, run(sc, c, inner_loop, profile, estimator=estimator, rig_out=rigs))
        errors[c] = rigs[0].error.result()
    return compare_result(name, inner_loop, profile, ms, estimator, errors)
