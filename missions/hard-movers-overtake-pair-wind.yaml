# Class: movers closing every gap, two obstacles overtaking side by side from behind, in a crosswind. The
# target flies North at 1.0 m/s from 30 m ahead (the vehicle is still closing on it); two spheres (r 1.5 m,
# E +-1.9 m, staggered 1 m) overtake at 2.45 m/s: no slot between them (clearance 0.0 m) and a lateral dodge
# meets one of them; a 6 m/s crosswind from the East. Feasible 1.6 m above or below their centres (0.58 m).
# Feasible by construction: tests/fc/avoidance/test_hard_feasibility.py runs a time-expanded 3-D A*
# over the true obstacle motion with a 0.5 m margin inside the fence and above the floor, offline.
name: hard-movers-overtake-pair-wind
description: >-
  two movers overtaking side by side, 6 m/s crosswind
frame: ned
duration_s: 50
controller: nt_st_smc
vehicle:
  spawn: [0, 0, 0]
  takeoff_alt_m: 10
  radius_m: 0.4
target:
  start: [30, 0, -10]
  motion: {type: linear, velocity: [1.0, 0, 0], stop_at: [62, 0, -10]}
obstacles:
  items:
    - {id: m1, position: [-14, 1.9, -10], radius: 1.5, velocity: [2.45, 0, 0]}
    - {id: m2, position: [-15, -1.9, -10], radius: 1.5, velocity: [2.45, 0, 0]}
arena: {min: [-30, -12, -18], max: [65, 12, -4], boundary: none}
success:
  capture_radius_m: 1.0
  capture_within_s: 50
  follow_radius_m: 2.0
  follow_median_m: 0.5
  min_clearance_m: 0.0              # as the paper missions (aim >= 0.2 m)
apf: {}
disturbance: {wind: {mean_ned_m_s: [0, -6, 0]}}
