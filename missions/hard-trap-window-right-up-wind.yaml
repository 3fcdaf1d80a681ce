# Class: concave trap, window off to one side and above, with wind. The wall of hard-trap-window-left-up with its
# window 12 m to the RIGHT (East) and 6 m above the straight line, and a 6 m/s wind from the East (blowing
# West, away from the window). Window clearance for the vehicle: 1.57 m at its centre.
# Feasible by construction: tests/fc/avoidance/test_hard_feasibility.py runs a time-expanded 3-D A*
# over the true obstacle motion with a 0.5 m margin inside the fence and above the floor, offline.
name: hard-trap-window-right-up-wind
description: >-
  closed wall, one window right and above, 6 m/s wind
frame: ned
duration_s: 60
controller: nt_st_smc
vehicle:
  spawn: [0, 0, 0]
  takeoff_alt_m: 10
  radius_m: 0.4
target:
  start: [36, 0, -10]
  motion: {type: static}
obstacles:
  items:
    - {id: w0, position: [20, -18, 0], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w1, position: [20, -18, -4], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w2, position: [20, -18, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w3, position: [20, -18, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w4, position: [20, -18, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w5, position: [20, -18, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w6, position: [20, -18, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w7, position: [20, -14, 0], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w8, position: [20, -14, -4], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w9, position: [20, -14, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w10, position: [20, -14, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w11, position: [20, -14, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w12, position: [20, -14, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w13, position: [20, -14, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w14, position: [20, -10, 0], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w15, position: [20, -10, -4], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w16, position: [20, -10, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w17, position: [20, -10, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w18, position: [20, -10, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w19, position: [20, -10, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w20, position: [20, -10, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w21, position: [20, -6, 0], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w22, position: [20, -6, -4], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w23, position: [20, -6, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w24, position: [20, -6, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w25, position: [20, -6, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w26, position: [20, -6, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w27, position: [20, -6, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w28, position: [20, -2, 0], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w29, position: [20, -2, -4], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w30, position: [20, -2, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w31, position: [20, -2, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w32, position: [20, -2, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w33, position: [20, -2, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w34, position: [20, -2, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w35, position: [20, 2, 0], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w36, position: [20, 2, -4], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w37, position: [20, 2, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w38, position: [20, 2, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w39, position: [20, 2, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w40, position: [20, 2, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w41, position: [20, 2, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w42, position: [20, 6, 0], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w43, position: [20, 6, -4], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w44, position: [20, 6, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w45, position: [20, 6, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w46, position: [20, 6, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w47, position: [20, 6, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w48, position: [20, 6, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w49, position: [20, 10, 0], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w50, position: [20, 10, -4], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w51, position: [20, 10, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w52, position: [20, 10, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w53, position: [20, 10, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w54, position: [20, 10, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w55, position: [20, 14, 0], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w56, position: [20, 14, -4], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w57, position: [20, 14, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w58, position: [20, 14, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w59, position: [20, 14, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w60, position: [20, 14, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w61, position: [20, 18, 0], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w62, position: [20, 18, -4], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w63, position: [20, 18, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w64, position: [20, 18, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w65, position: [20, 18, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w66, position: [20, 18, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w67, position: [20, 18, -24], radius: 2.5, velocity: [0, 0, 0]}
arena: {min: [-10, -12, -18], max: [45, 12, -4], boundary: none}
success:
  capture_radius_m: 1.0
  capture_within_s: 60
  follow_radius_m: 2.0
  follow_median_m: 0.5
  min_clearance_m: 0.0              # as the paper missions (aim >= 0.2 m)
apf: {}
disturbance: {wind: {mean_ned_m_s: [0, -6, 0]}}
