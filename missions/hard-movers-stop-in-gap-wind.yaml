# Class: movers that stop in the gap the sidestep steers into, with wind. A closed wall (N 20 m) with a window
# straight ahead (E 2, D -10 m) and one far up to the left (E -10, D -18 m); a crossing sphere (r 1.5 m)
# sweeps in front of the wall from the West while a sphere of the wall's size rolls in from the East at 1.5 m/s
# and stops in the near window (8 s in). The way left: the high window on the far side. A 7 m/s crosswind
# from the West.
# Feasible by construction: tests/fc/avoidance/test_hard_feasibility.py runs a time-expanded 3-D A*
# over the true obstacle motion with a 0.5 m margin inside the fence and above the floor, offline.
name: hard-movers-stop-in-gap-wind
description: >-
  a mover plugs the near window; the other is high on the far side; 7 m/s crosswind
frame: ned
duration_s: 60
controller: nt_st_smc
vehicle:
  spawn: [0, 0, 0]
  takeoff_alt_m: 10
  radius_m: 0.4
target:
  start: [36, 2, -10]
  motion: {type: static}
obstacles:
  items:
    - {id: w0, position: [20, -18, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w1, position: [20, -18, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w2, position: [20, -18, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w3, position: [20, -18, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w4, position: [20, -18, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w5, position: [20, -18, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w6, position: [20, -18, -26], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w7, position: [20, -14, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w8, position: [20, -14, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w9, position: [20, -14, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w10, position: [20, -14, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w11, position: [20, -14, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w12, position: [20, -14, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w13, position: [20, -14, -26], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w14, position: [20, -10, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w15, position: [20, -10, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w16, position: [20, -10, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w17, position: [20, -10, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w18, position: [20, -10, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w19, position: [20, -10, -26], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w20, position: [20, -6, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w21, position: [20, -6, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w22, position: [20, -6, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w23, position: [20, -6, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w24, position: [20, -6, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w25, position: [20, -6, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w26, position: [20, -6, -26], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w27, position: [20, -2, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w28, position: [20, -2, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w29, position: [20, -2, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w30, position: [20, -2, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w31, position: [20, -2, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w32, position: [20, -2, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w33, position: [20, -2, -26], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w34, position: [20, 2, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w35, position: [20, 2, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w36, position: [20, 2, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w37, position: [20, 2, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w38, position: [20, 2, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w39, position: [20, 2, -26], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w40, position: [20, 6, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w41, position: [20, 6, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w42, position: [20, 6, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w43, position: [20, 6, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w44, position: [20, 6, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w45, position: [20, 6, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w46, position: [20, 6, -26], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w47, position: [20, 10, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w48, position: [20, 10, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w49, position: [20, 10, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w50, position: [20, 10, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w51, position: [20, 10, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w52, position: [20, 10, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w53, position: [20, 10, -26], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w54, position: [20, 14, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w55, position: [20, 14, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w56, position: [20, 14, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w57, position: [20, 14, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w58, position: [20, 14, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w59, position: [20, 14, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w60, position: [20, 14, -26], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w61, position: [20, 18, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w62, position: [20, 18, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w63, position: [20, 18, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w64, position: [20, 18, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w65, position: [20, 18, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w66, position: [20, 18, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w67, position: [20, 18, -26], radius: 2.5, velocity: [0, 0, 0]}
    - {id: plug, position: [20, 14, -10], radius: 2.5, motion: {type: linear, velocity: [0, -1.5, 0], stop_at: [20, 2, -10]}}
    - {id: cross, position: [12, -12, -12], radius: 1.5, motion: {type: linear, velocity: [0, 1.5, 0], stop_at: [12, 14, -12]}}
arena: {min: [-10, -12, -18], max: [45, 12, -4], boundary: none}
success:
  capture_radius_m: 1.0
  capture_within_s: 60
  follow_radius_m: 2.0
  follow_median_m: 0.5
  min_clearance_m: 0.0              # as the paper missions (aim >= 0.2 m)
apf: {}
disturbance: {wind: {mean_ned_m_s: [0, 7, 0]}}
