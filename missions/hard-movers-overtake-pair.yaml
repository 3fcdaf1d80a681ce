# Class: movers closing every gap, two obstacles overtaking side by side from behind. The vehicle follows a
# target moving North at 1.2 m/s; two spheres (r 1.3 m) side by side at E +-1.75 m overtake at 2.4 m/s: the
# slot between them leaves 0.05 m of clearance and each lateral dodge runs into one of them. Feasible: 1.5 m
# above (or below) the target the clearance is 0.6 m and the follow distance 1.5 m (< 2 m).
# Feasible by construction: tests/fc/avoidance/test_hard_feasibility.py runs a time-expanded 3-D A*
# over the true obstacle motion with a 0.5 m margin inside the fence and above the floor, offline.
name: hard-movers-overtake-pair
description: >-
  two movers overtaking side by side from behind
frame: ned
duration_s: 45
controller: nt_st_smc
vehicle:
  spawn: [0, 0, 0]
  takeoff_alt_m: 10
  radius_m: 0.4
target:
  start: [6, 0, -10]
  motion: {type: linear, velocity: [1.2, 0, 0], stop_at: [52, 0, -10]}
obstacles:
  items:
    - {id: m1, position: [-26, 1.75, -10], radius: 1.3, velocity: [2.4, 0, 0]}
    - {id: m2, position: [-26, -1.75, -10], radius: 1.3, velocity: [2.4, 0, 0]}
arena: {min: [-30, -12, -18], max: [60, 12, -4], boundary: none}
success:
  capture_radius_m: 1.0
  capture_within_s: 45
  follow_radius_m: 2.0
  follow_median_m: 0.5
  min_clearance_m: 0.0              # as the paper missions (aim >= 0.2 m)
apf: {}
disturbance: {}
