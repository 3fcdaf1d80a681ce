# Class: movers closing every gap, a head-on mover filling a narrow tube. The only way through a closed wall
# (N 20 m, r 2.5 m spheres every 4 m) is a tube 10 m long (rings of 8 spheres r 2.5 m, 3.8 m off its axis at
# E 2, D -10 m, every 2 m; 0.9 m of clearance on the axis). A sphere of r 1.3 m comes down the tube head-on
# at 1.0 m/s and fills it: there is no point beside it with clearance >= 0 to both. The right move is to wait
# outside (and step aside as it leaves) and then go through.
# Feasible by construction: tests/fc/avoidance/test_hard_feasibility.py runs a time-expanded 3-D A*
# over the true obstacle motion with a 0.5 m margin inside the fence and above the floor, offline.
name: hard-movers-tube-headon
description: >-
  head-on mover in a narrow tube: wait outside
frame: ned
duration_s: 60
controller: nt_st_smc
vehicle:
  spawn: [0, 0, 0]
  takeoff_alt_m: 10
  radius_m: 0.4
target:
  start: [34, 2, -10]
  motion: {type: static}
obstacles:
  items:
    - {id: w0, position: [20, -18, 2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w1, position: [20, -18, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w2, position: [20, -18, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w3, position: [20, -18, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w4, position: [20, -18, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w5, position: [20, -18, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w6, position: [20, -18, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w7, position: [20, -14, 2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w8, position: [20, -14, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w9, position: [20, -14, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w10, position: [20, -14, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w11, position: [20, -14, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w12, position: [20, -14, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w13, position: [20, -14, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w14, position: [20, -10, 2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w15, position: [20, -10, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w16, position: [20, -10, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w17, position: [20, -10, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w18, position: [20, -10, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w19, position: [20, -10, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w20, position: [20, -10, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w21, position: [20, -6, 2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w22, position: [20, -6, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w23, position: [20, -6, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w24, position: [20, -6, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w25, position: [20, -6, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w26, position: [20, -6, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w27, position: [20, -6, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w28, position: [20, -2, 2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w29, position: [20, -2, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w30, position: [20, -2, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w31, position: [20, -2, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w32, position: [20, -2, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w33, position: [20, -2, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w34, position: [20, -2, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w35, position: [20, 2, 2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w36, position: [20, 2, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w37, position: [20, 2, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w38, position: [20, 2, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w39, position: [20, 2, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w40, position: [20, 2, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w41, position: [20, 6, 2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w42, position: [20, 6, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w43, position: [20, 6, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w44, position: [20, 6, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w45, position: [20, 6, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w46, position: [20, 6, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w47, position: [20, 6, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w48, position: [20, 10, 2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w49, position: [20, 10, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w50, position: [20, 10, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w51, position: [20, 10, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w52, position: [20, 10, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w53, position: [20, 10, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w54, position: [20, 10, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w55, position: [20, 14, 2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w56, position: [20, 14, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w57, position: [20, 14, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w58, position: [20, 14, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w59, position: [20, 14, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w60, position: [20, 14, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w61, position: [20, 14, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w62, position: [20, 18, 2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w63, position: [20, 18, -2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w64, position: [20, 18, -6], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w65, position: [20, 18, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w66, position: [20, 18, -14], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w67, position: [20, 18, -18], radius: 2.5, velocity: [0, 0, 0]}
    - {id: w68, position: [20, 18, -22], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t69, position: [20, -1.8, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t70, position: [20, -1.8, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t71, position: [20, -1.8, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t72, position: [20, 2, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t73, position: [20, 2, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t74, position: [20, 5.8, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t75, position: [20, 5.8, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t76, position: [20, 5.8, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t77, position: [22, -1.8, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t78, position: [22, -1.8, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t79, position: [22, -1.8, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t80, position: [22, 2, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t81, position: [22, 2, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t82, position: [22, 5.8, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t83, position: [22, 5.8, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t84, position: [22, 5.8, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t85, position: [24, -1.8, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t86, position: [24, -1.8, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t87, position: [24, -1.8, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t88, position: [24, 2, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t89, position: [24, 2, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t90, position: [24, 5.8, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t91, position: [24, 5.8, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t92, position: [24, 5.8, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t93, position: [26, -1.8, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t94, position: [26, -1.8, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t95, position: [26, -1.8, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t96, position: [26, 2, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t97, position: [26, 2, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t98, position: [26, 5.8, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t99, position: [26, 5.8, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t100, position: [26, 5.8, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t101, position: [28, -1.8, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t102, position: [28, -1.8, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t103, position: [28, -1.8, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t104, position: [28, 2, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t105, position: [28, 2, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t106, position: [28, 5.8, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t107, position: [28, 5.8, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t108, position: [28, 5.8, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t109, position: [30, -1.8, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t110, position: [30, -1.8, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t111, position: [30, -1.8, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t112, position: [30, 2, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t113, position: [30, 2, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t114, position: [30, 5.8, -13.8], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t115, position: [30, 5.8, -10], radius: 2.5, velocity: [0, 0, 0]}
    - {id: t116, position: [30, 5.8, -6.2], radius: 2.5, velocity: [0, 0, 0]}
    - {id: mover, position: [37, 2, -10], radius: 1.3, velocity: [-1, 0, 0]}
arena: {min: [-30, -12, -18], max: [45, 12, -4], boundary: none}
success:
  capture_radius_m: 1.0
  capture_within_s: 60
  follow_radius_m: 2.0
  follow_median_m: 0.5
  min_clearance_m: 0.0              # as the paper missions (aim >= 0.2 m)
apf: {}
disturbance: {}
