"""The onboard EKF's settings: PX4 EKF2's noise, gate and timing parameters, PX4's names and units. Pure.

Each field names its PX4 parameter in brackets (fc/config/params.py maps them). The defaults are PX4's where
PX4's suit the simulated sensors (the gates, the alignment), and tuned to the sim's own sensor models
(sim/plant/sensors.py SensorConfig) where PX4's are sized for real, vibrating hardware: PX4's default is given
in each doc string. The process noises follow PX4's convention: a variance (noise * dt)^2 per filter step of
dt = 1 / `filter_rate_hz`.
"""

from __future__ import annotations

from dataclasses import dataclass

from fc.contracts.schema import num
from fc.contracts.types import mypyc_attr


@mypyc_attr(native_class=False)
@dataclass(frozen=True, slots=True)
class EkfConfig:
    """Noise, gates and timing of the error-state EKF (fc.estimation.ekf)."""

    gyr_noise: float = num(0.003, lo=0.0001, hi=1.0, unit="rad/s",
                           doc="rate gyro noise for the covariance prediction (PX4 0.015) [EKF2_GYR_NOISE]")
    acc_noise: float = num(0.04, lo=0.001, hi=10.0, unit="m/s^2",
                           doc="accelerometer noise for the covariance prediction (PX4 0.35) [EKF2_ACC_NOISE]")
    gyr_b_noise: float = num(1.0e-3, lo=0.0, hi=1.0, unit="rad/s^2",
                             doc="process noise of the gyro bias (PX4 0.001) [EKF2_GYR_B_NOISE]")
    acc_b_noise: float = num(3.0e-3, lo=0.0, hi=1.0, unit="m/s^3",
                             doc="process noise of the accelerometer bias (PX4 0.003) [EKF2_ACC_B_NOISE]")
    gps_p_noise: float = num(1.8, lo=0.01, hi=10.0, unit="m",
                             doc="GPS horizontal position noise (PX4 0.5); white to the filter, so the sim's "
                                 "0.3 m error correlated over 2 s counts as about sigma sqrt(2 tau f_gps) = 1.9 m "
                                 "[EKF2_GPS_P_NOISE]")
    gps_v_noise: float = num(0.05, lo=0.01, hi=5.0, unit="m/s",
                             doc="GPS velocity noise (PX4 0.3), the sim's (0.1 hid the tilt and accelerometer bias "
                                 "walk that PX4's bias observability test removes) [EKF2_GPS_V_NOISE]")
    baro_noise: float = num(0.1, lo=0.01, hi=15.0, unit="m",
                            doc="barometric height noise (PX4 3.5) [EKF2_BARO_NOISE]")
    head_noise: float = num(0.1, lo=0.01, hi=1.0, unit="rad",
                            doc="magnetic heading noise (PX4 0.3) [EKF2_HEAD_NOISE]")
    mag_decl_deg: float = num(4.085, lo=-180.0, hi=180.0, unit="deg",
                              doc="magnetic declination; the default is the sim's field at home (PX4: from the "
                                  "world magnetic model) [EKF2_MAG_DECL]")
    gps_p_gate: float = num(5.0, lo=1.0, hi=10.0, unit="SD", doc="GPS position innovation gate [EKF2_GPS_P_GATE]")
    gps_v_gate: float = num(5.0, lo=1.0, hi=10.0, unit="SD", doc="GPS velocity innovation gate [EKF2_GPS_V_GATE]")
    baro_gate: float = num(5.0, lo=1.0, hi=10.0, unit="SD", doc="barometric height innovation gate [EKF2_BARO_GATE]")
    hdg_gate: float = num(2.6, lo=1.0, hi=10.0, unit="SD", doc="magnetic heading innovation gate [EKF2_HDG_GATE]")
    filter_rate_hz: float = num(100.0, lo=10.0, hi=500.0, unit="Hz",
                                doc="covariance prediction and fusion rate, on accumulated IMU data "
                                    "(PX4: 1e6 / EKF2_PREDICT_US)")
    align_s: float = num(1.0, lo=0.1, hi=30.0, unit="s",
                         doc="still on the ground this long: tilt from the accelerometer, heading from the mag")
    valid_s: float = num(2.0, lo=0.0, hi=60.0, unit="s",
                         doc="after alignment the filter converges this long (with GPS) before its state is valid")
    noaid_tout_s: float = num(5.0, lo=0.5, hi=60.0, unit="s",
                              doc="without GPS fused this long the horizontal solution is invalid [EKF2_NOAID_TOUT]")
    gps_tout_s: float = num(1.0, lo=0.1, hi=60.0, unit="s", doc="no GPS sample this long: GPS timed out")
    hpos_acc_max_m: float = num(5.0, lo=0.1, hi=1000.0, unit="m",
                                doc="1-sigma horizontal position accuracy beyond which it is invalid")
    tau_vel_s: float = num(0.0, lo=0.0, hi=10.0, unit="s",
                           doc="output predictor: time constant of the velocity's tracking of the filter's "
                               "corrections (PX4 0.25; 0.1 takes out as much chattering); 0 (with EKF2_TAU_POS 0, "
                               "the default: the hard scenes' margins moved with it) flies the filter's state "
                               "[EKF2_TAU_VEL]")
    tau_pos_s: float = num(0.0, lo=0.0, hi=10.0, unit="s",
                           doc="output predictor: time constant of the position's tracking of the filter's "
                               "corrections (PX4 0.25); 0: the filter's position [EKF2_TAU_POS]")
    gyro_cutoff_hz: float = num(40.0, lo=0.0, hi=1000.0, unit="Hz",
                                doc="low-pass cutoff of the body rates the controller reads (second-order "
                                    "Butterworth; 0 or at least half the IMU rate: off) [IMU_GYRO_CUTOFF]")
