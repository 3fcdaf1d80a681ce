# Class: concave trap whose only short way is underneath. A wall two rows deep (N 20 and 24 m, 100 spheres
# r 2.5 m every 4 m) spanning the fence sideways and up to above its top; under it a free slot from its lowest
# surface (D -5.5 m) down to the field's floor (2 m over the ground, D -2 m): the vehicle at D -10 m must go
# 4-6 m DOWN to pass. Clearance at D -3.5 m under a sphere: 1.6 m.
# Feasible by construction: tests/fc/avoidance/test_hard_feasibility.py runs a time-expanded 3-D A*
# over the true obstacle motion with a 0.5 m margin inside the fence and above the floor, offline.
name: hard-trap-under
description: >-
  two-row wall, the way is underneath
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
    - {id: a0, position: [20, -18, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a1, position: [20, -18, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a2, position: [20, -18, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a3, position: [20, -18, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a4, position: [20, -18, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a5, position: [20, -14, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a6, position: [20, -14, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a7, position: [20, -14, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a8, position: [20, -14, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a9, position: [20, -14, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a10, position: [20, -10, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a11, position: [20, -10, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a12, position: [20, -10, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a13, position: [20, -10, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a14, position: [20, -10, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a15, position: [20, -6, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a16, position: [20, -6, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a17, position: [20, -6, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a18, position: [20, -6, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a19, position: [20, -6, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a20, position: [20, -2, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a21, position: [20, -2, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a22, position: [20, -2, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a23, position: [20, -2, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a24, position: [20, -2, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a25, position: [20, 2, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a26, position: [20, 2, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a27, position: [20, 2, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a28, position: [20, 2, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a29, position: [20, 2, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a30, position: [20, 6, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a31, position: [20, 6, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a32, position: [20, 6, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a33, position: [20, 6, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a34, position: [20, 6, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a35, position: [20, 10, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a36, position: [20, 10, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a37, position: [20, 10, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a38, position: [20, 10, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a39, position: [20, 10, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a40, position: [20, 14, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a41, position: [20, 14, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a42, position: [20, 14, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a43, position: [20, 14, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a44, position: [20, 14, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a45, position: [20, 18, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a46, position: [20, 18, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a47, position: [20, 18, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a48, position: [20, 18, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a49, position: [20, 18, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b0, position: [24, -18, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b1, position: [24, -18, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b2, position: [24, -18, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b3, position: [24, -18, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b4, position: [24, -18, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b5, position: [24, -14, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b6, position: [24, -14, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b7, position: [24, -14, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b8, position: [24, -14, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b9, position: [24, -14, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b10, position: [24, -10, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b11, position: [24, -10, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b12, position: [24, -10, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b13, position: [24, -10, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b14, position: [24, -10, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b15, position: [24, -6, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b16, position: [24, -6, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b17, position: [24, -6, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b18, position: [24, -6, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b19, position: [24, -6, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b20, position: [24, -2, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b21, position: [24, -2, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b22, position: [24, -2, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b23, position: [24, -2, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b24, position: [24, -2, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b25, position: [24, 2, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b26, position: [24, 2, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b27, position: [24, 2, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b28, position: [24, 2, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b29, position: [24, 2, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b30, position: [24, 6, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b31, position: [24, 6, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b32, position: [24, 6, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b33, position: [24, 6, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b34, position: [24, 6, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b35, position: [24, 10, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b36, position: [24, 10, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b37, position: [24, 10, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b38, position: [24, 10, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b39, position: [24, 10, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b40, position: [24, 14, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b41, position: [24, 14, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b42, position: [24, 14, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b43, position: [24, 14, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b44, position: [24, 14, -24], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b45, position: [24, 18, -8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b46, position: [24, 18, -12], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b47, position: [24, 18, -16], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b48, position: [24, 18, -20], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b49, position: [24, 18, -24], radius: 2.5, velocity: [0, 0, 0]}
arena: {min: [-10, -12, -18], max: [45, 12, -3], boundary: none}
success:
  capture_radius_m: 1.0
  capture_within_s: 60
  follow_radius_m: 2.0
  follow_median_m: 0.5
  min_clearance_m: 0.0              # as the paper missions (aim >= 0.2 m)
apf: {}
disturbance: {}
