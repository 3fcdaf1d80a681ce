"""Seeded sensor models (IMU, magnetometer, barometer, GPS) and the ground truth, in HIL message units. Pure.

`Sensors(cfg, imu_rate_hz)` turns the plant truth into what PX4's simulator API carries:

- `imu(...)` -> `ImuSample`, the HIL_SENSOR fields in message order: accelerometer = specific force FRD
  [m/s^2] ((0, 0, -g) at rest and in hover, 0 in free fall), gyro = body rates FRD [rad/s], magnetometer
  = the configured Earth field (NED, Gauss) rotated to FRD, barometer = ISA pressure [hPa] at the
  (noisy) altitude AMSL, the matching pressure altitude [m] and the ISA temperature [degC].
- `gps(...)` -> `GpsSample`, the HIL_GPS fields: lat/lon [degE7], alt AMSL [mm], eph/epv [cm],
  ground speed, vn/ve/vd [cm/s], course over ground [cdeg], fix type, satellites.
- `truth(...)` -> `TruthSample`, the HIL_STATE_QUATERNION fields (no noise ever).

Noise: white Gaussian per sample on the IMU (from noise densities and the sample rate, as Gazebo's
IMU plugin: sigma = density sqrt(rate)), magnetometer and barometer (standard deviations), a first-order
Gauss-Markov error on the GPS position (stationary from the start) and white noise on the GPS velocity;
constant biases. `SensorConfig.enabled = False` gives ideal sensors (no noise, no bias). The IMU and the
GPS draw from separate seeded streams (`NormalStream`), so the output is a function of the seed and the
truth only (changing the GPS rate does not change the IMU noise). Plain floats on the hot path: this runs
at the control rate (500 Hz); the standard normals come in blocks from numpy's PCG64 generator, because
`random.Random.gauss` (a Python-level Box-Muller) costs ~0.9 us a draw, 10 draws a period.

Faults (`Sensors(cfg, rate, faults)`, fc.contracts.faults): `faulted_imu(t_s, ...)` / `faulted_gps(t_s, ...)`
apply each fault active at the sample's sim time as the sample leaves the model: GPS loss (no sample), a GPS
glitch (the position offset), a magnetometer disturbance (an added NED field, rotated to FRD), a stuck sensor
(its values from the last sample before the fault), a NaN sensor. The noise streams draw as without faults, so
outside the windows the samples are the seed's; `imu` / `gps` never look at faults (`faulted` tells the caller
which to call).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from fc.contracts.faults import FaultSpec
from fc.contracts.geometry import EARTH_RADIUS_M
from fc.contracts.hil_numbers import (
    GPS_FIX_TYPE_3D_FIX,
    HIL_SENSOR_UPDATED_ABS_PRESSURE,
    HIL_SENSOR_UPDATED_DIFF_PRESSURE,
    HIL_SENSOR_UPDATED_PRESSURE_ALT,
    HIL_SENSOR_UPDATED_TEMPERATURE,
    HIL_SENSOR_UPDATED_XACC,
    HIL_SENSOR_UPDATED_XGYRO,
    HIL_SENSOR_UPDATED_XMAG,
    HIL_SENSOR_UPDATED_YACC,
    HIL_SENSOR_UPDATED_YGYRO,
    HIL_SENSOR_UPDATED_YMAG,
    HIL_SENSOR_UPDATED_ZACC,
    HIL_SENSOR_UPDATED_ZGYRO,
    HIL_SENSOR_UPDATED_ZMAG,
)
from fc.contracts.schema import num
from fc.contracts.types import G_M_S2, ZERO3, Quat, Vec3, fast_tuple, mypyc_attr

# HIL_SENSOR.fields_updated bits (MAVLink HIL_SENSOR_UPDATED_FLAGS; PX4 SimulatorMavlink.hpp SensorSource)
HIL_SENSOR_ACCEL = HIL_SENSOR_UPDATED_XACC | HIL_SENSOR_UPDATED_YACC | HIL_SENSOR_UPDATED_ZACC
HIL_SENSOR_GYRO = HIL_SENSOR_UPDATED_XGYRO | HIL_SENSOR_UPDATED_YGYRO | HIL_SENSOR_UPDATED_ZGYRO
HIL_SENSOR_MAG = HIL_SENSOR_UPDATED_XMAG | HIL_SENSOR_UPDATED_YMAG | HIL_SENSOR_UPDATED_ZMAG
HIL_SENSOR_BARO = HIL_SENSOR_UPDATED_ABS_PRESSURE | HIL_SENSOR_UPDATED_PRESSURE_ALT | HIL_SENSOR_UPDATED_TEMPERATURE
HIL_SENSOR_DIFF_PRESS = HIL_SENSOR_UPDATED_DIFF_PRESSURE  # not simulated (no airspeed sensor on a quadrotor)
HIL_SENSOR_FIELDS_UPDATED = HIL_SENSOR_ACCEL | HIL_SENSOR_GYRO | HIL_SENSOR_MAG | HIL_SENSOR_BARO  # 0x1BFF

# International Standard Atmosphere, troposphere (valid to 11 km AMSL)
ISA_P0_PA = 101325.0  # sea-level pressure [Pa]
ISA_T0_K = 288.15  # sea-level temperature [K]
ISA_LAPSE_K_M = 0.0065  # temperature lapse rate [K/m]
ISA_EXPONENT = 5.25588  # g0 M / (R* L), ICAO: 9.80665 * 0.0289644 / (8.31432 * 0.0065)
KELVIN_0_C = 273.15
_ISA_H_MAX_M = 0.999 * ISA_T0_K / ISA_LAPSE_K_M  # keeps the power base positive for absurd altitudes

_MG_PER_M_S2 = 1000.0 / G_M_S2  # milli-g per m/s^2 (g as the plant uses it)


def isa_pressure_hpa(alt_amsl_m: float) -> float:
    """Static pressure [hPa] of the ISA troposphere at alt_amsl_m [m]."""
    h = alt_amsl_m if alt_amsl_m < _ISA_H_MAX_M else _ISA_H_MAX_M
    return 0.01 * ISA_P0_PA * math.pow(1.0 - ISA_LAPSE_K_M * h / ISA_T0_K, ISA_EXPONENT)


def isa_altitude_m(pressure_hpa: float) -> float:
    """Pressure altitude [m] of an ISA static pressure [hPa] (inverse of `isa_pressure_hpa`)."""
    return ISA_T0_K / ISA_LAPSE_K_M * (1.0 - math.pow(100.0 * pressure_hpa / ISA_P0_PA, 1.0 / ISA_EXPONENT))


def isa_temperature_degc(alt_amsl_m: float) -> float:
    """Static temperature [degC] of the ISA troposphere at alt_amsl_m [m]."""
    return ISA_T0_K - ISA_LAPSE_K_M * alt_amsl_m - KELVIN_0_C


class ImuSample(NamedTuple):
    """HIL_SENSOR payload (without time, fields_updated and id), in message field order."""

    xacc_m_s2: float
    yacc_m_s2: float
    zacc_m_s2: float
    xgyro_rad_s: float
    ygyro_rad_s: float
    zgyro_rad_s: float
    xmag_gauss: float
    ymag_gauss: float
    zmag_gauss: float
    abs_pressure_hpa: float
    diff_pressure_hpa: float
    pressure_alt_m: float
    temperature_degc: float


class GpsSample(NamedTuple):
    """HIL_GPS payload (without time and id), in message field order."""

    fix_type: int
    lat_degE7: int
    lon_degE7: int
    alt_mm: int  # AMSL
    eph_cm: int
    epv_cm: int
    vel_cm_s: int  # ground speed
    vn_cm_s: int
    ve_cm_s: int
    vd_cm_s: int
    cog_cdeg: int  # course over ground, [0, 36000)
    satellites_visible: int


class TruthSample(NamedTuple):
    """HIL_STATE_QUATERNION payload (without time), in message field order."""

    q_wxyz: Quat  # FRD -> NED (MAVLink attitude_quaternion)
    rollspeed_rad_s: float  # body rates FRD
    pitchspeed_rad_s: float
    yawspeed_rad_s: float
    lat_degE7: int
    lon_degE7: int
    alt_mm: int  # AMSL
    vx_cm_s: int  # NED
    vy_cm_s: int
    vz_cm_s: int
    ind_airspeed_cm_s: int  # |v| (no wind relative airspeed modelled)
    true_airspeed_cm_s: int
    xacc_mg: int  # specific force FRD [milli-g] (what PX4 reads as vehicle_acceleration: -1000 z at rest)
    yacc_mg: int
    zacc_mg: int


def rotate_ned_to_frd(q_wxyz: Quat, v_ned: Vec3) -> Vec3:
    """R(q)^T v: a NED vector in body FRD axes (q: FRD -> NED)."""
    w, x, y, z = q_wxyz
    n, e, d = v_ned
    return ((1.0 - 2.0 * (y * y + z * z)) * n + 2.0 * (x * y + w * z) * e + 2.0 * (x * z - w * y) * d,
            2.0 * (x * y - w * z) * n + (1.0 - 2.0 * (x * x + z * z)) * e + 2.0 * (y * z + w * x) * d,
            2.0 * (x * z + w * y) * n + 2.0 * (y * z - w * x) * e + (1.0 - 2.0 * (x * x + y * y)) * d)


def _i16(v: int) -> int:
    return -32768 if v < -32768 else 32767 if v > 32767 else v


def _u16(v: int) -> int:
    return 0 if v < 0 else 65534 if v > 65534 else v  # 65535 means "unknown" in HIL_GPS


class NormalStream:
    """Seeded standard normal draws as plain floats, generated in blocks (numpy PCG64, SeedSequence([seed, stream]))."""

    __slots__ = ("_block", "_buf", "_gen", "_i")

    def __init__(self, seed: int, stream: int, block: int = 8192) -> None:
        self._gen = np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), int(stream)])))
        self._block = int(block)
        self._buf: list[float] = []
        self._i = 0

    def take(self, n: int) -> list[float]:
        """The next n standard normal draws (n <= block)."""
        i = self._i
        j = i + n
        if j > len(self._buf):
            self._buf = self._gen.standard_normal(self._block).tolist()
            i, j = 0, n
        self._i = j
        return self._buf[i:j]


IMU_STREAM = 1  # NormalStream ids per model
GPS_STREAM = 2

# HIL_SENSOR fields (ImuSample indices) of each sensor a fault can hold or blank
IMU_FIELDS: dict[str, tuple[int, ...]] = {"accel": (0, 1, 2), "gyro": (3, 4, 5), "mag": (6, 7, 8), "baro": (9, 11, 12)}


# The Vec3 fields' annotations are quoted: compiled, mypyc keeps a quoted one as text (typing.get_type_hints
# reads it) and turns an unquoted tuple alias into `type` (fc.platform.accel).
@mypyc_attr(native_class=False)
@dataclass(frozen=True, slots=True)
class SensorConfig:
    """Sensor noise, biases, GPS rate and the home origin (defaults: PX4 SITL at Zurich, Gazebo-like noise)."""

    enabled: bool = True  # false: ideal sensors (no noise, no bias)
    seed: int = num(0, lo=0, doc="noise random seed")
    accel_noise_density: float = num(0.004, lo=0.0, hi=1.0, unit="m/s^2/sqrt(Hz)")
    accel_bias_frd_m_s2: "Vec3" = num(ZERO3, lo=-5.0, hi=5.0, unit="m/s^2")  # noqa: UP037
    gyro_noise_density: float = num(3.394e-4, lo=0.0, hi=0.1, unit="rad/s/sqrt(Hz)")
    gyro_bias_frd_rad_s: "Vec3" = num(ZERO3, lo=-1.0, hi=1.0, unit="rad/s")  # noqa: UP037
    mag_earth_ned_gauss: "Vec3" = num((0.21, 0.015, 0.43), lo=-1.0, hi=1.0, unit="Gauss",  # noqa: UP037
                                    doc="Earth field at home, NED")
    mag_noise_gauss: float = num(0.005, lo=0.0, hi=1.0, unit="Gauss", doc="std per sample")
    mag_bias_frd_gauss: "Vec3" = num(ZERO3, lo=-1.0, hi=1.0, unit="Gauss")  # noqa: UP037
    baro_noise_m: float = num(0.1, lo=0.0, hi=100.0, unit="m", doc="std per sample, as altitude")
    baro_bias_m: float = num(0.0, lo=-1000.0, hi=1000.0, unit="m")
    gps_rate_hz: float = num(10.0, lo=0.0, lo_open=True, hi=1000.0, unit="Hz")
    gps_horizontal_noise_m: float = num(0.3, lo=0.0, hi=100.0, unit="m", doc="std of the N and E error")
    gps_vertical_noise_m: float = num(0.5, lo=0.0, hi=100.0, unit="m", doc="std of the D error")
    gps_noise_tau_s: float = num(2.0, lo=0.0, hi=3600.0, unit="s", doc="position error correlation time; 0: white")
    gps_velocity_noise_m_s: float = num(0.05, lo=0.0, hi=10.0, unit="m/s", doc="std per axis")
    gps_eph_m: float = num(1.0, lo=0.0, hi=600.0, unit="m", doc="reported horizontal accuracy")
    gps_epv_m: float = num(1.5, lo=0.0, hi=600.0, unit="m", doc="reported vertical accuracy")
    gps_satellites: int = num(10, lo=0, hi=254)
    home_lat_deg: float = num(47.397742, lo=-89.0, hi=89.0, unit="deg")
    home_lon_deg: float = num(8.545594, lo=-180.0, hi=180.0, unit="deg")
    home_alt_m: float = num(488.0, lo=-500.0, hi=9000.0, unit="m", doc="AMSL of the NED origin")


class Sensors:
    """The sensor suite of one vehicle: seeded noise streams plus the unit conversions to HIL messages."""

    __slots__ = (
        "_alt0",
        "_bax", "_bay", "_baz", "_bgx", "_bgy", "_bgz", "_bmx", "_bmy", "_bmz", "_bbaro",
        "_cfg",
        "_deg_e7_per_m_lat",
        "_deg_e7_per_m_lon",
        "_eph_cm", "_epv_cm",
        "_faults", "_faults_on", "_held", "_last_gps", "_last_imu",
        "_normals_gps",
        "_normals_imu",
        "_gm_a", "_gm_bh", "_gm_bv",
        "_gps_en", "_gps_ee", "_gps_ed",
        "_gps_on",
        "_imu_on",
        "_lat0_e7",
        "_lon0_e7",
        "_mn", "_me", "_md",
        "_sa", "_sg", "_sm", "_sb", "_sv",
    )  # fmt: skip

    def __init__(self, cfg: SensorConfig, imu_rate_hz: float, faults: tuple[FaultSpec, ...] = ()) -> None:
        """cfg: noise, biases and home; imu_rate_hz: HIL_SENSOR rate [Hz], turns noise densities into std devs;
        faults: injected over their windows of sim time (the `t_s` of `imu` and `gps`)."""
        if not imu_rate_hz > 0.0:
            raise ValueError(f"imu_rate_hz must be > 0, got {imu_rate_hz}")
        self._cfg = cfg
        self._faults = tuple(faults)
        self._faults_on = len(self._faults) > 0
        self._held: list[tuple[float, ...] | GpsSample | None] = [None] * len(self._faults)  # stuck values per fault
        self._last_imu: ImuSample | None = None  # the last samples given (what a stuck sensor repeats)
        self._last_gps: GpsSample | None = None
        on = bool(cfg.enabled)
        self._imu_on = on
        root = math.sqrt(imu_rate_hz)
        self._sa = cfg.accel_noise_density * root if on else 0.0
        self._sg = cfg.gyro_noise_density * root if on else 0.0
        self._sm = cfg.mag_noise_gauss if on else 0.0
        self._sb = cfg.baro_noise_m if on else 0.0
        ab = cfg.accel_bias_frd_m_s2 if on else ZERO3
        gb = cfg.gyro_bias_frd_rad_s if on else ZERO3
        mb = cfg.mag_bias_frd_gauss if on else ZERO3
        self._bax, self._bay, self._baz = (float(v) for v in ab)
        self._bgx, self._bgy, self._bgz = (float(v) for v in gb)
        self._bmx, self._bmy, self._bmz = (float(v) for v in mb)
        self._bbaro = cfg.baro_bias_m if on else 0.0
        self._mn, self._me, self._md = (float(v) for v in cfg.mag_earth_ned_gauss)
        self._normals_imu = NormalStream(cfg.seed, IMU_STREAM).take
        self._normals_gps = NormalStream(cfg.seed, GPS_STREAM).take
        # GPS: first-order Gauss-Markov position error e <- a e + sigma sqrt(1 - a^2) n, stationary from the start
        self._gps_on = on
        dt_gps = 1.0 / cfg.gps_rate_hz
        a = math.exp(-dt_gps / cfg.gps_noise_tau_s) if cfg.gps_noise_tau_s > 0.0 else 0.0
        self._gm_a = a
        sh = cfg.gps_horizontal_noise_m if on else 0.0
        sv = cfg.gps_vertical_noise_m if on else 0.0
        self._gm_bh = sh * math.sqrt(1.0 - a * a)
        self._gm_bv = sv * math.sqrt(1.0 - a * a)
        self._sv = cfg.gps_velocity_noise_m_s if on else 0.0
        if on:
            zn, ze, zd = self._normals_gps(3)
            self._gps_en, self._gps_ee, self._gps_ed = sh * zn, sh * ze, sv * zd
        else:
            self._gps_en = self._gps_ee = self._gps_ed = 0.0
        # flat-earth geodetic conversion around home (the same as fc.contracts.geometry.ned_to_geodetic), hoisted
        self._lat0_e7 = cfg.home_lat_deg * 1e7
        self._lon0_e7 = cfg.home_lon_deg * 1e7
        self._alt0 = cfg.home_alt_m
        self._deg_e7_per_m_lat = math.degrees(1.0 / EARTH_RADIUS_M) * 1e7
        self._deg_e7_per_m_lon = math.degrees(1.0 / (EARTH_RADIUS_M * math.cos(math.radians(cfg.home_lat_deg)))) * 1e7
        self._eph_cm = _u16(round(cfg.gps_eph_m * 100.0))
        self._epv_cm = _u16(round(cfg.gps_epv_m * 100.0))

    @property
    def config(self) -> SensorConfig:
        return self._cfg

    @property
    def gps_period_us(self) -> int:
        """GPS sample period [us] of sim time."""
        return round(1e6 / self._cfg.gps_rate_hz)

    # ------------------------------------------------------------------ hot path (every control period)
    def imu(self, q_wxyz: Quat, w_frd_rad_s: Vec3, f_frd_m_s2: Vec3, alt_amsl_m: float) -> ImuSample:
        """One HIL_SENSOR sample, without faults (`faulted_imu` applies them).

        q_wxyz: attitude FRD -> NED; w_frd_rad_s: body rates [rad/s]; f_frd_m_s2: specific force
        (Plant.specific_force_frd()) [m/s^2]; alt_amsl_m: true altitude AMSL [m].
        """
        w, x, y, z = q_wxyz
        mn, me, md = self._mn, self._me, self._md
        # R^T m_ned (columns of R(q), as fc.contracts.geometry.rotate_inv)
        mx = (1.0 - 2.0 * (y * y + z * z)) * mn + 2.0 * (x * y + w * z) * me + 2.0 * (x * z - w * y) * md
        my = 2.0 * (x * y - w * z) * mn + (1.0 - 2.0 * (x * x + z * z)) * me + 2.0 * (y * z + w * x) * md
        mz = 2.0 * (x * z + w * y) * mn + 2.0 * (y * z - w * x) * me + (1.0 - 2.0 * (x * x + y * y)) * md
        fx, fy, fz = f_frd_m_s2
        p, q, r = w_frd_rad_s
        if self._imu_on:
            z0, z1, z2, z3, z4, z5, z6, z7, z8, z9 = self._normals_imu(10)
            sa, sg, sm = self._sa, self._sg, self._sm
            fx, fy, fz = fx + self._bax + sa * z0, fy + self._bay + sa * z1, fz + self._baz + sa * z2
            p, q, r = p + self._bgx + sg * z3, q + self._bgy + sg * z4, r + self._bgz + sg * z5
            mx, my, mz = mx + self._bmx + sm * z6, my + self._bmy + sm * z7, mz + self._bmz + sm * z8
            h = alt_amsl_m + self._bbaro + self._sb * z9
        else:
            h = alt_amsl_m
        return fast_tuple(ImuSample, (fx, fy, fz, p, q, r, mx, my, mz, isa_pressure_hpa(h), 0.0, h,
                                      isa_temperature_degc(alt_amsl_m)))

    @property
    def faulted(self) -> bool:
        """Faults were given: sample with `faulted_imu` / `faulted_gps` (the plain methods never look at them)."""
        return self._faults_on

    def faulted_imu(self, t_s: float, q_wxyz: Quat, w_frd_rad_s: Vec3, f_frd_m_s2: Vec3,
                    alt_amsl_m: float) -> ImuSample:
        """`imu(...)` with the faults active at sim time t_s [s] applied."""
        return self._fault_imu(t_s, self.imu(q_wxyz, w_frd_rad_s, f_frd_m_s2, alt_amsl_m), q_wxyz)

    def _fault_imu(self, t_s: float, sample: ImuSample, q_wxyz: Quat) -> ImuSample:
        """`sample` with the faults active at t_s applied (remembered as the last sample given)."""
        vals = list(sample)
        changed = False
        for i, fault in enumerate(self._faults):
            kind = fault.type
            if kind == "gps_loss" or kind == "gps_glitch" or fault.sensor == "gps":
                continue
            if not fault.active(t_s):
                self._held[i] = None
                continue
            changed = True
            if kind == "mag_disturbance":
                fn = fault.field_ned_gauss
                if fn is not None:
                    bx, by, bz = rotate_ned_to_frd(q_wxyz, (fn[0], fn[1], fn[2]))
                    vals[6] += bx
                    vals[7] += by
                    vals[8] += bz
                continue
            fields = IMU_FIELDS[fault.sensor or "gyro"]
            if kind == "nan":
                for k in fields:
                    vals[k] = math.nan
                continue
            held = self._held[i]  # stuck: the values of the last sample before the fault
            if not isinstance(held, tuple):
                last = self._last_imu if self._last_imu is not None else sample
                held = self._held[i] = tuple(last[k] for k in fields)
            for j, k in enumerate(fields):
                vals[k] = held[j]
        out = ImuSample(*vals) if changed else sample
        self._last_imu = out
        return out

    def truth(self, p_ned_m: Vec3, v_ned_m_s: Vec3, q_wxyz: Quat, w_frd_rad_s: Vec3, f_frd_m_s2: Vec3) -> TruthSample:
        """The HIL_STATE_QUATERNION ground truth (geodetic from the home origin, integer units rounded)."""
        pn, pe, pd = p_ned_m
        vn, ve, vd = v_ned_m_s
        fx, fy, fz = f_frd_m_s2
        k = _MG_PER_M_S2
        vx, vy, vz = round(vn * 100.0), round(ve * 100.0), round(vd * 100.0)
        ax, ay, az = round(fx * k), round(fy * k), round(fz * k)
        if not (-32768 <= vx <= 32767 and -32768 <= vy <= 32767 and -32768 <= vz <= 32767
                and -32768 <= ax <= 32767 and -32768 <= ay <= 32767 and -32768 <= az <= 32767):
            vx, vy, vz, ax, ay, az = _i16(vx), _i16(vy), _i16(vz), _i16(ax), _i16(ay), _i16(az)
        speed_cm_s = round(100.0 * math.sqrt(vn * vn + ve * ve + vd * vd))
        if speed_cm_s > 65534:
            speed_cm_s = 65534
        return fast_tuple(TruthSample, (
            q_wxyz, w_frd_rad_s[0], w_frd_rad_s[1], w_frd_rad_s[2],
            round(self._lat0_e7 + pn * self._deg_e7_per_m_lat),
            round(self._lon0_e7 + pe * self._deg_e7_per_m_lon),
            round((self._alt0 - pd) * 1000.0),
            vx, vy, vz, speed_cm_s, speed_cm_s, ax, ay, az,
        ))  # fmt: skip

    # ------------------------------------------------------------------ GPS (gps_rate_hz of sim time)
    def faulted_gps(self, t_s: float, p_ned_m: Vec3, v_ned_m_s: Vec3) -> GpsSample | None:
        """`gps(...)` with the faults active at sim time t_s [s] applied; None: no sample (a GPS loss). The noise
        advances as without faults (a glitch offsets the true position, to which the same noise is added)."""
        pn, pe, pd = p_ned_m
        for fault in self._faults:
            off = fault.offset_ned_m
            if fault.type == "gps_glitch" and off is not None and fault.active(t_s):
                pn, pe, pd = pn + off[0], pe + off[1], pd + off[2]
        return self._fault_gps(t_s, self.gps((pn, pe, pd), v_ned_m_s))

    def gps(self, p_ned_m: Vec3, v_ned_m_s: Vec3) -> GpsSample:
        """One HIL_GPS sample, without faults (`faulted_gps` applies them); advances the position error by one GPS
        period (call at gps_rate_hz)."""
        pn, pe, pd = p_ned_m
        vn, ve, vd = v_ned_m_s
        if self._gps_on:
            z0, z1, z2, z3, z4, z5 = self._normals_gps(6)
            a, bh, bv = self._gm_a, self._gm_bh, self._gm_bv
            self._gps_en = en = a * self._gps_en + bh * z0
            self._gps_ee = ee = a * self._gps_ee + bh * z1
            self._gps_ed = ed = a * self._gps_ed + bv * z2
            pn, pe, pd = pn + en, pe + ee, pd + ed
            sv = self._sv
            vn, ve, vd = vn + sv * z3, ve + sv * z4, vd + sv * z5
        ground = math.sqrt(vn * vn + ve * ve)
        cog = math.degrees(math.atan2(ve, vn))
        if cog < 0.0:
            cog += 360.0
        cog_cdeg = round(cog * 100.0)
        return GpsSample(
            GPS_FIX_TYPE_3D_FIX,
            round(self._lat0_e7 + pn * self._deg_e7_per_m_lat),
            round(self._lon0_e7 + pe * self._deg_e7_per_m_lon),
            round((self._alt0 - pd) * 1000.0),
            self._eph_cm, self._epv_cm,
            _u16(round(ground * 100.0)),
            _i16(round(vn * 100.0)), _i16(round(ve * 100.0)), _i16(round(vd * 100.0)),
            0 if cog_cdeg >= 36000 else cog_cdeg,
            self._cfg.gps_satellites,
        )  # fmt: skip

    def _fault_gps(self, t_s: float, sample: GpsSample) -> GpsSample | None:
        """A GPS loss gives no sample; a stuck GPS repeats the last sample before the fault."""
        out: GpsSample | None = sample
        for i, fault in enumerate(self._faults):
            kind = fault.type
            if kind != "gps_loss" and not (kind == "stuck" and fault.sensor == "gps"):
                continue
            if not fault.active(t_s):
                self._held[i] = None
            elif kind == "gps_loss":
                out = None
            else:
                held = self._held[i]
                if not isinstance(held, GpsSample):
                    held = self._held[i] = self._last_gps if self._last_gps is not None else sample
                out = held
        if out is not None:
            self._last_gps = out
        return out
