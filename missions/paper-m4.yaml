# Paper mission 4: static and dynamic obstacles, moving target ([P] section 4, Tables 5 and 7, Figs 24-28;
# control.md 5). Paper numbers are verbatim, in ENU (paper x = East, y = North, z = Up); choices marked [C].
name: paper-m4
description: >-
  Mission 4 of the paper: Table 5 obstacles, O1-O3 static and O4-O6 moving with the Table 7 velocities
  (as Table 6) scaled by 0.1 [C] and reflected at the arena walls [C]; the target moves from (40, 43) to
  (25, 43). The paper reports capture at (35, 43) (Fig 25) or (30, 43) (Fig 27) and the end at (25, 43).
frame: enu
duration_s: 60                      # [C]
controller: nt_st_smc               # [P]
vehicle:
  spawn: [-10, -20, 0]              # [P] start (-10, -20); on the ground z = 0 [C]
  takeoff_alt_m: 12                 # [C]
  radius_m: 0.4                     # [C]
target:
  start: [40, 43, 12]               # [P] (40, 43); z = 12 [C]
  motion:                           # [P] towards (25, 43); speed 0.3 m/s [C]; stops there (50 s)
    type: linear
    velocity: [-0.3, 0, 0]
    stop_at: [25, 43, 12]
obstacles:
  velocity_scale: 0.1               # [C] Table 7 "c t(i)" read as velocity c; x 0.1 gives |v| 1.0-1.1 m/s
  velocity_table: |
    Table 7 [P] "Obstacles velocity".
    | Obstacle | v_x    | v_y     | v_z    |
    | 1        | 0      | 0       | 0      |
    | 2        | 0      | 0       | 0      |
    | 3        | 0      | 0       | 0      |
    | 4        | 8 t(i) | -5 t(i) | 4 t(i) |
    | 5        | 5 t(i) | -10 t(i)| 2 t(i) |
    | 6        | 4 t(i) | 10 t(i) | 3 t(i) |
  items:                            # [P] Table 5 centres, Table 7 coefficients as velocities; radius 2.0 m [C]
    - {id: o1, position: [12, 30, 15], radius: 2.0, velocity: [0, 0, 0]}
    - {id: o2, position: [35, 35, 12], radius: 2.0, velocity: [0, 0, 0]}
    - {id: o3, position: [1, 27, 12], radius: 2.0, velocity: [0, 0, 0]}
    - {id: o4, position: [0, 10, 12], radius: 2.0, velocity: [8, -5, 4]}
    - {id: o5, position: [0, 0, 12], radius: 2.0, velocity: [5, -10, 2]}
    - {id: o6, position: [-20, -8, 12], radius: 2.0, velocity: [4, 10, 3]}
arena: {min: [-25, -25, 8], max: [45, 50, 18], boundary: reflect}   # [C]
success:                            # [C] control.md 5
  capture_radius_m: 1.0
  capture_within_s: 60
  follow_radius_m: 2.0
  min_clearance_m: 0.0              # aim >= 0.2 m
  follow_median_m: 0.5
apf: {}
disturbance: {}
