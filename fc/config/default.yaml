# quadsitl flight controller defaults (control.md section 2). Every key is checked strictly:
# an unknown key or a bad value is an error naming the key. Units are in the key names or comments.
controller: nt_st_smc          # st_smc (Table 2) | nt_st_smc (Table 4)
inner_loop: physical           # physical (the full cascade, the only mode over MAVLink) | ideal (paper harness)
control_rate_hz: 500           # one step per HIL_SENSOR (id 0)

model:                         # what the model-based laws assume: the `paper` profile (Table 1)
  mass_kg: 3.23
  inertia_kg_m2: [0.11, 0.19, 0.013]
  arm_m: 0.23
  c_thrust_n_s2: 3.13e-5
  c_drag_nm_s2: 7.5e-7
  rotor_inertia_kg_m2: 6.0e-5
  tau_motor_s: 0.03
  thrust_to_weight: 2.0
  radius_m: 0.4

gains:                         # paper Tables 2 and 4 (OCR digits read as control.md 2.6); k1 = k2 = k
  st_smc:
    x: {k: 22.2, lam: 0.92}    # North
    y: {k: 16.1, lam: 1.17}    # East
    z: {k: 21.5, lam: 1.55}    # Down
    roll: {k: 11.5, lam: 5.0}
    pitch: {k: 11.5, lam: 5.5}
    yaw: {k: 11.5, lam: 0.98}
    delta: 0.17
  nt_st_smc:
    x: {k: 18.5, lam: 6.9}
    y: {k: 16.1, lam: 2.8}
    z: {k: 25.03, lam: 2.0}
    roll: {k: 11.5, lam: 3.0}
    pitch: {k: 11.5, lam: 4.19}
    yaw: {k: 10.0, lam: 3.17}
    delta: 0.1
    gamma: 1.3333333333333333  # p/q = 4/3 (Table 4's 0.75 read as q/p)

position_rules: {rho: 0.5, s_lin: 0.02, eps: 0.5, w_max: 1.0}    # D4 s_lin [m/s], D5 eps [m/s], w_max [m/s^2]
attitude_rules: {rho: 0.5, s_lin: 0.0, eps: 0.0, w_max: 5.0}     # w_max [rad/s^2]

physical: {c_pos: 0.1, filter_a_max_rad_s2: 20.0}   # position k scaled by c_pos in the real cascade
ideal: {c_pos: 1.0, filter_a_max_rad_s2: 10.0}      # paper reproduction: raw thrust vector drives translation

command_filter: {wn_rad_s: 20.0, zeta: 0.9}
position: {tilt_max_deg: 35.0, f_down_min_g: 0.3, u1_max_frac: 0.8, cos_tilt_min: 0.5}

nav:                           # mode behaviour; PX4 parameter names in fc/config/tree.py
  takeoff_alt_m: 2.5           # MIS_TAKEOFF_ALT
  takeoff_tol_m: 0.2
  land_speed_m_s: 0.7          # MPC_LAND_SPEED
  rtl_alt_m: 30.0              # RTL_RETURN_ALT (PX4: 60; our arenas are small)
  k_goto_1_s: 0.5              # attraction outside follow-target; 0.5 damps the loop with the reference generator (zeta ~0.7)
  acceptance_radius_m: 1.0     # NAV_ACC_RAD
  idle_throttle: 0.1           # MPC_THR_MIN: rotors spin at idle while armed on the ground
  disarm_land_s: 2.0           # COM_DISARM_LAND
  disarm_preflight_s: 10.0     # COM_DISARM_PRFLT
  land_detect_s: 1.0
  max_tilt_arm_deg: 30.0
  state_timeout_s: 0.5

apf:                           # avoidance field: defaults of control.md 4.3 in fc/avoidance/apf.py ApfConfig, plus the
                               # velocity-obstacle sidestep and brake of the dynamic variant (fc/avoidance/apf.py docstring)
  vo_t_h_s: 4.0                # APF_VO_TH: sidestep horizon [s]; 0 = off (the field of control.md 4.3 alone)
  vo_margin_m: 0.5             # APF_VO_MARGIN: miss distance aimed at beyond r + r_uav [m]
  vo_k: 1.0                    # APF_VO_K: gain on (missing miss distance) / (time to closest approach)
  vo_lag_s: 1.0                # APF_VO_LAG: response lag [s] (reference generator 2 / w_r)
  vo_eta_m3_s: 0.1             # APF_VO_ETA: Khatib gain while the sidestep is on [m^3/s] (eta_m3_s otherwise)
refgen: {}                     # APF -> SMC reference generator: control.md 4.4 in fc/avoidance/apf.py RefGenConfig

failsafe:                      # link-loss failsafes; PX4 parameter names in fc/config/tree.py FailsafeConfig
  offboard_loss_s: 1.0         # COM_OF_LOSS_T
  offboard_loss_action: hold   # COM_OBL_RC_ACT: hold | land | rtl
  gcs_loss_s: 10.0             # COM_DL_LOSS_T
  gcs_loss_action: hold        # NAV_DLL_ACT: off | hold | rtl | land (PX4 default: off; we enable it)
  target_loss_s: 1.0           # follow-target stream stale after this long
  action_delay_s: 5.0          # COM_FAIL_ACT_T: hold first, then act
  pos_fs_eph_m: 5.0            # COM_POS_FS_EPH: position estimate valid below this accuracy, lost at 2.5 times it

link:                          # who may talk to the fc; PX4/ArduPilot parameter names in fc/config/tree.py LinkConfig
  gcs_sysid: 255               # MAV_GCS_SYSID: the configured ground station (QGC, MAVProxy and the gcs script use 255)
  api_sysid: 245               # MAV_API_SYSID: the configured client of the API link (MAVSDK's default)
  mavlink1: drop               # MAV_PROTO_V1: drop | accept MAVLink 1 frames (never on a signed-only link)
  unknown_msgs: drop           # MAV_UNKNOWN_MSG: drop | accept message ids outside the dialect
  gcs_signing: auto            # MAV_GCS_SIGN: auto (signed-only once a key exists) | required | off
  api_signing: "off"           # MAV_API_SIGN: off (unsigned, MAVSDK cannot sign; loopback bind only) | auto | required
  signing_setup: gcs           # MAV_SIGN_SETUP: the link SETUP_SIGNING may come on (from 127.0.0.1): off | gcs | api

fence:                         # the geofence about home; PX4 parameter names in fc/config/tree.py FenceConfig
  action: hold                 # GF_ACTION: none | warn | hold | rtl | land (PX4 numbering 0, 1, 2, 3, 5; no terminate)
  max_hor_dist_m: 0.0          # GF_MAX_HOR_DIST: 0 = off
  max_ver_dist_m: 0.0          # GF_MAX_VER_DIST: 0 = off
  box_n_min_m: 0.0             # GF_BOX_N_MIN .. GF_BOX_D_MAX: a box about home (NED); an axis of zero size is off
  box_n_max_m: 0.0
  box_e_min_m: 0.0
  box_e_max_m: 0.0
  box_d_min_m: 0.0             # Down: minus the box's height above home
  box_d_max_m: 0.0
  margin_m: 1.0                # GF_MARGIN: a breach holds, and a follow goal stops, this far inside

follow:                        # Follow-target's offset from a MAVLink FOLLOW_TARGET target (PX4's FLW_TGT_*, defaults and
                               # ranges as PX4; fc/flight/follow.py). The world stream's target is followed on itself.
  distance_m: 8.0              # FLW_TGT_DST: horizontal distance from the target [m], >= 1
  height_m: 8.0                # FLW_TGT_HT: height above home (2d, terrain) or the target (3d) [m], >= 8
  angle_deg: 180.0             # FLW_TGT_FA: from the target's course, clockwise: 0 front, 90 right, 180 behind
  responsiveness: 0.1          # FLW_TGT_RS: target estimate filter time constant [s] in [0, 1]; lower = more responsive
  alt_mode: 2d                 # FLW_TGT_ALT_M: 2d | terrain | 3d (PX4 0, 1, 2; terrain = home's ground here)
  max_vel_m_s: 5.0             # FLW_TGT_MAX_VEL: tangential speed limit while the orbit angle turns [m/s]
estimator: ekf                 # EKF2_EN: ekf (the onboard EKF on HIL_SENSOR + HIL_GPS) | truth (HIL_STATE_QUATERNION)
ekf:                           # the onboard EKF (fc/estimation/ekf.py); PX4 EKF2 names in fc/estimation/config.py
  gyr_noise: 0.003             # EKF2_GYR_NOISE [rad/s] (PX4 0.015; the sim's gyro is cleaner than real hardware)
  acc_noise: 0.04              # EKF2_ACC_NOISE [m/s^2] (PX4 0.35)
  gyr_b_noise: 0.001           # EKF2_GYR_B_NOISE [rad/s^2]
  acc_b_noise: 0.003           # EKF2_ACC_B_NOISE [m/s^3]
  gps_p_noise: 1.8             # EKF2_GPS_P_NOISE [m] (PX4 0.5; the sim's GPS error is correlated over 2 s)
  gps_v_noise: 0.05            # EKF2_GPS_V_NOISE [m/s] (PX4 0.3; the sim's)
  baro_noise: 0.1              # EKF2_BARO_NOISE [m] (PX4 3.5)
  head_noise: 0.1              # EKF2_HEAD_NOISE [rad] (PX4 0.3)
  mag_decl_deg: 4.085          # EKF2_MAG_DECL [deg]: the sim's field at home
  gps_p_gate: 5.0              # EKF2_GPS_P_GATE [SD]
  gps_v_gate: 5.0              # EKF2_GPS_V_GATE [SD]
  baro_gate: 5.0               # EKF2_BARO_GATE [SD]
  hdg_gate: 2.6                # EKF2_HDG_GATE [SD]
