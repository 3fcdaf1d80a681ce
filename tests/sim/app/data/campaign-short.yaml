# A 15-s cut of paper-m1 for the campaign tests (flights of about a second compiled; no capture in 15 s).
# Paper numbers are verbatim, in ENU (paper x = East, y = North, z = Up); our choices are marked [C].
name: campaign-short
description: >-
  Mission 1 of the paper: six static obstacles (Table 5), fixed target at (20, 43).
  The paper prints the M1 start as (-10, 20); M2-M4 and the figures use (-10, -20), used here.
frame: enu
duration_s: 15
controller: nt_st_smc               # [P] the paper flies the missions with the NT-ST-SMC
vehicle:
  spawn: [-10, -20, 0]              # [P] start (-10, -20); on the ground z = 0 [C]
  takeoff_alt_m: 12                 # [C] climbs to ENU z = 12, the targets' height
  radius_m: 0.4                     # [C]
target:
  start: [20, 43, 12]               # [P] (20, 43); z = 12 [C]
  motion: {type: static}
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
  capture_within_s: 15
  follow_radius_m: 2.0
  min_clearance_m: 0.0              # aim >= 0.2 m
  follow_median_m: 0.5
apf: {}                             # fc defaults (control.md 4.3)
disturbance: {}
