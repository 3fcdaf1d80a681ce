# Hard follow 2: a target looping a 10 m square at 1.45 m/s: four sharp (90 deg) corners per lap.
# Probes the follow goal at a corner, where the target's velocity turns at once by 2.05 m/s: a goal that lags
# overshoots the corner and is more than 2 m behind after it (2.03 m at 1.4 m/s); one that leads cuts it.
# Feasible: the vehicle may turn at 4 m/s^2 (reference limit), so cutting a corner at 1.45 m/s costs at most
# v^2 / (2 a) ~ 0.26 m of overshoot per axis; the straight legs (6.9 s each) are flown at a constant velocity
# well under the 3 m/s limit. No obstacles.
name: hard-follow-corners
description: >-
  A target on a closed 10 m x 10 m square at 1.45 m/s (90 deg corners), looping; capture, then follow.
frame: ned
duration_s: 50
controller: nt_st_smc
vehicle:
  spawn: [0, 0, 0]
  takeoff_alt_m: 10
  radius_m: 0.4
target:
  start: [5, 5, -10]
  motion:
    type: waypoints
    speed: 1.45
    points: [[5, -5, -10], [-5, -5, -10], [-5, 5, -10]]
    loop: true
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
