# Hard follow 1: a target circling at 1.5 m/s (radius 5 m, 0.3 rad/s), no obstacles.
# Probes the follow goal's lag on a steadily turning target: a goal that only matches the target's velocity
# trails it on the inside of the turn (0.6-0.8 m at 1.3 m/s); one that feeds the target's acceleration
# forward through the reference generator stays on it. Feasible: the centripetal acceleration is
# v^2 / r = 0.45 m/s^2 (the reference's limit is 4 m/s^2, the vehicle's tilt limit 35 deg ~ 6.9 m/s^2) and
# 1.5 m/s is half the horizontal speed limit; the vehicle climbs at the circle's centre, 5 m from the target.
name: hard-follow-circle
description: >-
  A target on a horizontal circle of radius 5 m at 1.5 m/s; capture within 20 s, then follow for 40 s.
frame: ned
duration_s: 50
controller: nt_st_smc
vehicle:
  spawn: [0, 0, 0]
  takeoff_alt_m: 10
  radius_m: 0.4
target:
  start: [5, 0, -10]
  motion: {type: circle, center: [0, 0, -10], radius: 5, angular_speed: 0.3}
obstacles:
  velocity_scale: 1.0
  items: []
arena: {min: [-15, -15, -20], max: [15, 15, -2], boundary: none}
success:
  capture_radius_m: 1.0
  capture_within_s: 20
  follow_radius_m: 2.0
  follow_median_m: 0.5
  min_clearance_m: 0.0
apf: {}
disturbance: {}
