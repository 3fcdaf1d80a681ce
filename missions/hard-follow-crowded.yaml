# Hard follow 3: a static target that three movers close in on (from North, East and South) and stop short of.
# Probes following when obstacles crowd the target: each sphere (radius 1.2 m) stops with its centre 1.9 m
# from the target, so its surface is 0.7 m away and a vehicle (radius 0.4 m) sitting on the target keeps
# 0.3 m of clearance; the West side stays free. The follow band holds only if the vehicle stays on the target
# (or just off it on the free side) instead of being pushed West by the three fields while they close in.
# Feasible: the target point itself is 0.3 m clear of every sphere at all times (the movers approach at
# 0.5 m/s along straight lines through the target and stop at 1.9 m), so sitting still on it succeeds.
name: hard-follow-crowded
description: >-
  Static target at (0, 10, -10) NED; spheres from N, E and S approach at 0.5 m/s and stop 0.7 m (surface) short.
frame: ned
duration_s: 45
controller: nt_st_smc
vehicle:
  spawn: [0, 0, 0]
  takeoff_alt_m: 10
  radius_m: 0.4
target:
  start: [0, 10, -10]
  motion: {type: static}
obstacles:
  velocity_scale: 1.0
  items:
    - {id: north, position: [10, 10, -10], radius: 1.2, motion: {type: linear, velocity: [-0.5, 0, 0], stop_at: [1.9, 10, -10]}}
    - {id: east, position: [0, 20, -10], radius: 1.2, motion: {type: linear, velocity: [0, -0.5, 0], stop_at: [0, 11.9, -10]}}
    - {id: south, position: [-10, 10, -10], radius: 1.2, motion: {type: linear, velocity: [0.5, 0, 0], stop_at: [-1.9, 10, -10]}}
arena: {min: [-15, -5, -20], max: [15, 25, -2], boundary: none}
success:
  capture_radius_m: 1.0
  capture_within_s: 20
  follow_radius_m: 2.0
  follow_median_m: 0.5
  min_clearance_m: 0.0
apf: {}
disturbance: {}
