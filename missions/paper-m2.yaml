# Paper mission 2: static obstacles, moving target ([P] section 4, Table 5, Figs 16-17; control.md 5).
# Paper numbers are verbatim, in ENU (paper x = East, y = North, z = Up); our choices are marked [C].
name: paper-m2
description: >-
  Mission 2 of the paper: the six static obstacles of Table 5; the target moves from (25, 43) to (5, 43)
  and stops there. The paper reports capture at (10, 43) and the end at (5, 43).
frame: enu
duration_s: 60                      # [C]
controller: nt_st_smc               # [P]
vehicle:
  spawn: [-10, -20, 0]              # [P] start (-10, -20); on the ground z = 0 [C]
  takeoff_alt_m: 12                 # [C]
  radius_m: 0.4                     # [C]
target:
  start: [25, 43, 12]               # [P] (25, 43); z = 12 [C]
  motion:                           # [P] towards (5, 43); speed 0.5 m/s [C]; stops there (40 s)
    type: linear
    velocity: [-0.5, 0, 0]
    stop_at: [5, 43, 12]
obstacles:
  velocity_scale: 1.0               # static mission: no velocities to scale
  items:                            # [P] Table 5 centres; radius 2.0 m [C]; v = 0 [P]
    - {id: o1, position: [12, 30, 15], radius: 2.0, velocity: [0, 0, 0]}
    - {id: o2, position: [35, 35, 12], radius: 2.0, velocity: [0, 0, 0]}
    - {id: o3, position: [1, 27, 12], radius: 2.0, velocity: [0, 0, 0]}
    - {id: o4, position: [0, 10, 12], radius: 2.0, velocity: [0, 0, 0]}
    - {id: o5, position: [0, 0, 12], radius: 2.0, velocity: [0, 0, 0]}
    - {id: o6, position: [-20, -8, 12], radius: 2.0, velocity: [0, 0, 0]}
arena: {min: [-25, -25, 8], max: [45, 50, 18], boundary: reflect}   # [C]
success:                            # [C] control.md 5
  capture_radius_m: 1.0
  capture_within_s: 60
  follow_radius_m: 2.0
  min_clearance_m: 0.0              # aim >= 0.2 m
  follow_median_m: 0.5
apf: {}
disturbance: {}
