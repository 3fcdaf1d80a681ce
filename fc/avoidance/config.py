"""`ApfConfig`: the avoidance field's parameters, with ranges and units (`apf:` in missions, APF_* parameters)."""

from __future__ import annotations

from dataclasses import dataclass

from fc.contracts.names import ApfVariant
from fc.contracts.schema import ConfigError, num


@dataclass(frozen=True, slots=True)
class ApfConfig:
    """Avoidance field parameters (control.md 4.3 defaults; `apf:` in missions, APF_* parameters)."""

    variant: ApfVariant = "dynamic"
    k_p_1_s: float = num(0.25, lo=0.0, lo_open=True, hi=10.0, unit="1/s", doc="attraction gain")
    eta_m3_s: float = num(4.0, lo=0.0, hi=1000.0, unit="m^3/s", doc="repulsion gain (paper's 'm')")
    rho_0_m: float = num(5.0, lo=0.0, lo_open=True, hi=100.0, unit="m", doc="influence distance")
    k_t: float = num(1.0, lo=0.0, hi=10.0, doc="tangential weight (dynamic)")
    a_max_m_s2: float = num(4.0, lo=0.0, lo_open=True, hi=50.0, unit="m/s^2", doc="braking for rho_eff")
    t_h_s: float = num(4.0, lo=0.0, hi=60.0, unit="s", doc="prediction horizon T_h")
    kappa_m_s: float = num(0.5, lo=0.0, hi=10.0, unit="m/s", doc="time penalty on predicted distance")
    v_max_m_s: float = num(3.0, lo=0.0, lo_open=True, hi=50.0, unit="m/s", doc="horizontal speed limit")
    vz_max_m_s: float = num(1.5, lo=0.0, lo_open=True, hi=20.0, unit="m/s", doc="vertical speed limit")
    r_uav_m: float = num(0.4, lo=0.0, hi=10.0, unit="m", doc="vehicle radius")
    rho_min_m: float = num(0.05, lo=0.0, lo_open=True, hi=10.0, unit="m", doc="clamp of rho in the force")
    tangent_min: float = num(0.2, lo=0.0, hi=1.0, doc="below this |u_T - (u_T.n) n| the latched tangent is used")
    lm_speed_m_s: float = num(0.1, lo=0.0, hi=10.0, unit="m/s", doc="stall: speed below this ...")
    lm_dist_m: float = num(1.0, lo=0.0, hi=100.0, unit="m", doc="... farther than this from the target ...")
    lm_stall_s: float = num(2.0, lo=0.0, lo_open=True, hi=60.0, unit="s", doc="... for this long")
    lm_progress_m: float = num(0.5, lo=0.0, hi=100.0, unit="m", doc="no progress: less than this ...")
    lm_window_s: float = num(5.0, lo=0.0, lo_open=True, hi=120.0, unit="s", doc="... in this window")
    escape_s: float = num(3.0, lo=0.0, hi=60.0, unit="s", doc="escape duration (0 disables escapes)")
    escape_offset_m: float = num(5.0, lo=0.0, lo_open=True, hi=100.0, unit="m", doc="sub-goal offset")
    rate_hz: float = num(50.0, lo=0.0, lo_open=True, hi=1000.0, unit="Hz", doc="planner rate")
    vo_t_h_s: float = num(4.0, lo=0.0, hi=60.0, unit="s",
                          doc="sidestep horizon: closest approaches within this are acted on (dynamic; 0: off)")
    vo_margin_m: float = num(0.5, lo=0.0, hi=10.0, unit="m", doc="sidestep: miss distance aimed at beyond r + r_uav")
    vo_k: float = num(1.0, lo=0.0, hi=10.0, doc="sidestep gain on (missing miss distance) / (time to closest approach)")
    vo_lag_s: float = num(1.0, lo=0.0, hi=10.0, unit="s",
                          doc="sidestep: the measured velocity is kept this long (reference generator lag 2/w_r)")
    vo_eta_m3_s: float = num(0.1, lo=0.0, hi=1000.0, unit="m^3/s",
                             doc="repulsion gain of the dynamic field while the sidestep is on (a last-resort floor)")

    pln_nodes: float = num(3000.0, lo=0.0, hi=100000.0,
                         doc="local planner: expansions per search (0: no planner, the field alone)")
    pln_slice: float = num(60.0, lo=1.0, hi=100000.0,
                           doc="local planner: units of search work per update (the field keeps flying)")
    pln_grid_m: float = num(1.0, lo=0.25, hi=5.0, unit="m", doc="local planner: lattice step")
    pln_margin_m: float = num(0.5, lo=0.0, hi=5.0, unit="m", doc="local planner: clearance kept beyond r + r_uav")
    pln_horizon_s: float = num(8.0, lo=0.5, hi=30.0, unit="s",
                               doc="local planner: movers predicted (constant velocity) this far")
    pln_radius_m: float = num(30.0, lo=5.0, hi=100.0, unit="m", doc="local planner: search radius about the vehicle")
    pln_speed_m_s: float = num(2.5, lo=0.1, hi=50.0, unit="m/s", doc="local planner: planned horizontal speed")
    pln_stuck_s: float = num(3.0, lo=0.1, hi=120.0, unit="s",
                             doc="local planner: search when no progress of lm_progress_m in this long")
    pln_ttc_s: float = num(3.0, lo=0.0, hi=30.0, unit="s",
                           doc="local planner: search when the command meets a mover within this (0: never)")
    pln_replan_s: float = num(1.0, lo=0.1, hi=60.0, unit="s", doc="local planner: replan period while tracking")
    pln_kp_1_s: float = num(1.0, lo=0.0, lo_open=True, hi=10.0, unit="1/s", doc="local planner: carrot gain")
    pln_mem_s: float = num(0.5, lo=0.0, hi=60.0, unit="s", doc="local planner: cost of a well-visited place")

    def validate(self) -> None:
        if not self.rho_min_m < self.rho_0_m:
            raise ConfigError(f"rho_min_m: must be < rho_0_m ({self.rho_0_m}), got {self.rho_min_m}")
