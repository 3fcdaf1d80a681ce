# Class: concave trap whose only short way is underneath, with wind and a moving target. Three rows (N 18, 22,
# 26 m, 150 spheres r 2.5 m every 4 m) spanning the fence; the free slot under them runs from D -5 m down to
# the floor (D -2 m); a 5 m/s wind from the South-West, and the target creeping East at 0.3 m/s behind the wall.
# Feasible by construction: tests/fc/avoidance/test_hard_feasibility.py runs a time-expanded 3-D A*
# over the true obstacle motion with a 0.5 m margin inside the fence and above the floor, offline.
name: hard-trap-under-wind
description: >-
  three-row wall, the way is underneath, 5 m/s wind
frame: ned
duration_s: 60
controller: nt_st_smc
vehicle:
  spawn: [0, 0, 0]
  takeoff_alt_m: 10
  radius_m: 0.4
target:
  start: [38, -4, -10]
  motion: {type: linear, velocity: [0, 0.3, 0], stop_at: [38, 8, -10]}
obstacles:
  items:
    - {id: a0, position: [18, -18, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a1, position: [18, -18, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a2, position: [18, -18, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a3, position: [18, -18, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a4, position: [18, -18, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a5, position: [18, -14, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a6, position: [18, -14, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a7, position: [18, -14, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a8, position: [18, -14, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a9, position: [18, -14, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a10, position: [18, -10, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a11, position: [18, -10, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a12, position: [18, -10, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a13, position: [18, -10, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a14, position: [18, -10, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a15, position: [18, -6, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a16, position: [18, -6, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a17, position: [18, -6, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a18, position: [18, -6, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a19, position: [18, -6, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a20, position: [18, -2, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a21, position: [18, -2, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a22, position: [18, -2, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a23, position: [18, -2, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a24, position: [18, -2, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a25, position: [18, 2, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a26, position: [18, 2, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a27, position: [18, 2, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a28, position: [18, 2, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a29, position: [18, 2, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a30, position: [18, 6, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a31, position: [18, 6, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a32, position: [18, 6, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a33, position: [18, 6, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a34, position: [18, 6, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a35, position: [18, 10, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a36, position: [18, 10, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a37, position: [18, 10, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a38, position: [18, 10, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a39, position: [18, 10, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a40, position: [18, 14, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a41, position: [18, 14, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a42, position: [18, 14, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a43, position: [18, 14, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a44, position: [18, 14, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a45, position: [18, 18, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a46, position: [18, 18, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a47, position: [18, 18, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a48, position: [18, 18, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: a49, position: [18, 18, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b0, position: [22, -18, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b1, position: [22, -18, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b2, position: [22, -18, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b3, position: [22, -18, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b4, position: [22, -18, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b5, position: [22, -14, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b6, position: [22, -14, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b7, position: [22, -14, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b8, position: [22, -14, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b9, position: [22, -14, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b10, position: [22, -10, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b11, position: [22, -10, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b12, position: [22, -10, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b13, position: [22, -10, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b14, position: [22, -10, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b15, position: [22, -6, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b16, position: [22, -6, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b17, position: [22, -6, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b18, position: [22, -6, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b19, position: [22, -6, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b20, position: [22, -2, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b21, position: [22, -2, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b22, position: [22, -2, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b23, position: [22, -2, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b24, position: [22, -2, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b25, position: [22, 2, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b26, position: [22, 2, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b27, position: [22, 2, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b28, position: [22, 2, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b29, position: [22, 2, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b30, position: [22, 6, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b31, position: [22, 6, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b32, position: [22, 6, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b33, position: [22, 6, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b34, position: [22, 6, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b35, position: [22, 10, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b36, position: [22, 10, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b37, position: [22, 10, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b38, position: [22, 10, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b39, position: [22, 10, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b40, position: [22, 14, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b41, position: [22, 14, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b42, position: [22, 14, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b43, position: [22, 14, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b44, position: [22, 14, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b45, position: [22, 18, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b46, position: [22, 18, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b47, position: [22, 18, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b48, position: [22, 18, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: b49, position: [22, 18, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c0, position: [26, -18, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c1, position: [26, -18, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c2, position: [26, -18, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c3, position: [26, -18, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c4, position: [26, -18, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c5, position: [26, -14, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c6, position: [26, -14, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c7, position: [26, -14, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c8, position: [26, -14, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c9, position: [26, -14, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c10, position: [26, -10, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c11, position: [26, -10, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c12, position: [26, -10, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c13, position: [26, -10, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c14, position: [26, -10, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c15, position: [26, -6, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c16, position: [26, -6, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c17, position: [26, -6, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c18, position: [26, -6, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c19, position: [26, -6, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c20, position: [26, -2, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c21, position: [26, -2, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c22, position: [26, -2, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c23, position: [26, -2, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c24, position: [26, -2, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c25, position: [26, 2, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c26, position: [26, 2, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c27, position: [26, 2, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c28, position: [26, 2, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c29, position: [26, 2, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c30, position: [26, 6, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c31, position: [26, 6, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c32, position: [26, 6, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c33, position: [26, 6, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c34, position: [26, 6, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c35, position: [26, 10, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c36, position: [26, 10, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c37, position: [26, 10, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c38, position: [26, 10, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c39, position: [26, 10, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c40, position: [26, 14, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c41, position: [26, 14, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c42, position: [26, 14, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c43, position: [26, 14, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c44, position: [26, 14, -23.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c45, position: [26, 18, -7.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c46, position: [26, 18, -11.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c47, position: [26, 18, -15.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c48, position: [26, 18, -19.5], radius: 2.5, velocity: [0, 0, 0]}
    - {id: c49, position: [26, 18, -23.5], radius: 2.5, velocity: [0, 0, 0]}
arena: {min: [-10, -12, -18], max: [45, 12, -3], boundary: none}
success:
  capture_radius_m: 1.0
  capture_within_s: 60
  follow_radius_m: 2.0
  follow_median_m: 0.5
  min_clearance_m: 0.0              # as the paper missions (aim >= 0.2 m)
apf: {}
disturbance: {wind: {mean_ned_m_s: [3.5, 3.5, 0]}}
