# Class: concave trap, a deep U, with wind and a moving target. 76 spheres (r 1.5 m every 2.4 m) in four
# layers (D -6 to -13.2 m) form a U 14.4 m deep and 14.4 m wide, open towards the vehicle; the target moves
# slowly West behind its bottom; an 8 m/s wind blows from the North (into the U). Fence top: D -22 m.
# Feasible by construction: tests/fc/avoidance/test_hard_feasibility.py runs a time-expanded 3-D A*
# over the true obstacle motion with a 0.5 m margin inside the fence and above the floor, offline.
name: hard-trap-deep-u-wind
description: >-
  deep four-layer U, moving target, 8 m/s wind
frame: ned
duration_s: 60
controller: nt_st_smc
vehicle:
  spawn: [0, 0, 0]
  takeoff_alt_m: 10
  radius_m: 0.4
target:
  start: [33, 3, -10]
  motion: {type: linear, velocity: [0, -0.2, 0], stop_at: [33, -5, -10]}
obstacles:
  items:
    - {id: u0, position: [12, -7.2, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u1, position: [12, 7.2, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u2, position: [14.4, -7.2, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u3, position: [14.4, 7.2, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u4, position: [16.8, -7.2, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u5, position: [16.8, 7.2, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u6, position: [19.2, -7.2, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u7, position: [19.2, 7.2, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u8, position: [21.6, -7.2, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u9, position: [21.6, 7.2, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u10, position: [24, -7.2, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u11, position: [24, 7.2, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u12, position: [26.4, -7.2, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u13, position: [26.4, 7.2, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u14, position: [26.4, -4.8, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u15, position: [26.4, -2.4, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u16, position: [26.4, -8.88178e-16, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u17, position: [26.4, 2.4, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u18, position: [26.4, 4.8, -6], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u19, position: [12, -7.2, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u20, position: [12, 7.2, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u21, position: [14.4, -7.2, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u22, position: [14.4, 7.2, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u23, position: [16.8, -7.2, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u24, position: [16.8, 7.2, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u25, position: [19.2, -7.2, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u26, position: [19.2, 7.2, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u27, position: [21.6, -7.2, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u28, position: [21.6, 7.2, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u29, position: [24, -7.2, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u30, position: [24, 7.2, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u31, position: [26.4, -7.2, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u32, position: [26.4, 7.2, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u33, position: [26.4, -4.8, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u34, position: [26.4, -2.4, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u35, position: [26.4, -8.88178e-16, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u36, position: [26.4, 2.4, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u37, position: [26.4, 4.8, -8.4], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u38, position: [12, -7.2, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u39, position: [12, 7.2, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u40, position: [14.4, -7.2, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u41, position: [14.4, 7.2, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u42, position: [16.8, -7.2, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u43, position: [16.8, 7.2, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u44, position: [19.2, -7.2, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u45, position: [19.2, 7.2, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u46, position: [21.6, -7.2, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u47, position: [21.6, 7.2, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u48, position: [24, -7.2, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u49, position: [24, 7.2, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u50, position: [26.4, -7.2, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u51, position: [26.4, 7.2, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u52, position: [26.4, -4.8, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u53, position: [26.4, -2.4, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u54, position: [26.4, -8.88178e-16, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u55, position: [26.4, 2.4, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u56, position: [26.4, 4.8, -10.8], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u57, position: [12, -7.2, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u58, position: [12, 7.2, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u59, position: [14.4, -7.2, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u60, position: [14.4, 7.2, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u61, position: [16.8, -7.2, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u62, position: [16.8, 7.2, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u63, position: [19.2, -7.2, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u64, position: [19.2, 7.2, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u65, position: [21.6, -7.2, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u66, position: [21.6, 7.2, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u67, position: [24, -7.2, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u68, position: [24, 7.2, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u69, position: [26.4, -7.2, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u70, position: [26.4, 7.2, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u71, position: [26.4, -4.8, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u72, position: [26.4, -2.4, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u73, position: [26.4, -8.88178e-16, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u74, position: [26.4, 2.4, -13.2], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u75, position: [26.4, 4.8, -13.2], radius: 1.5, velocity: [0, 0, 0]}
arena: {min: [-10, -14, -17], max: [45, 14, -4], boundary: none}
success:
  capture_radius_m: 1.0
  capture_within_s: 60
  follow_radius_m: 2.0
  follow_median_m: 0.5
  min_clearance_m: 0.0              # as the paper missions (aim >= 0.2 m)
apf: {}
disturbance: {wind: {mean_ned_m_s: [-8, 0, 0]}}
