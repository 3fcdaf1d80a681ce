# Class: concave trap, a deep three-layer U. 48 spheres (r 1.5 m every 2.4 m) in three layers (D -7, -10,
# -13 m) form a U open towards the vehicle: arms at E +-6 m from N 14 to 26 m, bottom at N 26 m; the target is
# behind the bottom (N 32 m). The field runs into the bottom and stays there. Ways out: over the U's top
# (D < -15 m) or back out and round an arm.
# Feasible by construction: tests/fc/avoidance/test_hard_feasibility.py runs a time-expanded 3-D A*
# over the true obstacle motion with a 0.5 m margin inside the fence and above the floor, offline.
name: hard-trap-deep-u
description: >-
  deep three-layer U, target behind its bottom
frame: ned
duration_s: 60
controller: nt_st_smc
vehicle:
  spawn: [0, 0, 0]
  takeoff_alt_m: 10
  radius_m: 0.4
target:
  start: [32, 0, -10]
  motion: {type: static}
obstacles:
  items:
    - {id: u0, position: [14, -6, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u1, position: [14, 6, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u2, position: [16.4, -6, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u3, position: [16.4, 6, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u4, position: [18.8, -6, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u5, position: [18.8, 6, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u6, position: [21.2, -6, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u7, position: [21.2, 6, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u8, position: [23.6, -6, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u9, position: [23.6, 6, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u10, position: [26, -6, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u11, position: [26, 6, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u12, position: [26, -3.6, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u13, position: [26, -1.2, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u14, position: [26, 1.2, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u15, position: [26, 3.6, -7], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u16, position: [14, -6, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u17, position: [14, 6, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u18, position: [16.4, -6, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u19, position: [16.4, 6, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u20, position: [18.8, -6, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u21, position: [18.8, 6, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u22, position: [21.2, -6, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u23, position: [21.2, 6, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u24, position: [23.6, -6, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u25, position: [23.6, 6, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u26, position: [26, -6, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u27, position: [26, 6, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u28, position: [26, -3.6, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u29, position: [26, -1.2, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u30, position: [26, 1.2, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u31, position: [26, 3.6, -10], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u32, position: [14, -6, -13], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u33, position: [14, 6, -13], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u34, position: [16.4, -6, -13], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u35, position: [16.4, 6, -13], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u36, position: [18.8, -6, -13], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u37, position: [18.8, 6, -13], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u38, position: [21.2, -6, -13], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u39, position: [21.2, 6, -13], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u40, position: [23.6, -6, -13], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u41, position: [23.6, 6, -13], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u42, position: [26, -6, -13], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u43, position: [26, 6, -13], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u44, position: [26, -3.6, -13], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u45, position: [26, -1.2, -13], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u46, position: [26, 1.2, -13], radius: 1.5, velocity: [0, 0, 0]}
    - {id: u47, position: [26, 3.6, -13], radius: 1.5, velocity: [0, 0, 0]}
arena: {min: [-10, -14, -17], max: [45, 14, -4], boundary: none}
success:
  capture_radius_m: 1.0
  capture_within_s: 60
  follow_radius_m: 2.0
  follow_median_m: 0.5
  min_clearance_m: 0.0              # as the paper missions (aim >= 0.2 m)
apf: {}
disturbance: {}
