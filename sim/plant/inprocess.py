"""In-process simulator: the plant and its clock for a controller in the same process. Pure.

No sockets, no sleeps, deterministic and faster than real time. Each control period the caller reads
`state()` (the truth, as HIL_STATE_QUATERNION carries it; `estimator_status()` is its status), runs its controller
(the FlightController, or for the paper comparison its Cascade alone), and hands the StepOutput to `advance`, which
holds the commands for `physics_hz / control_hz` plant steps (ZOH). With `ideal=True` translation follows the
controller's raw commanded thrust vector (control.md 2.7), the paper-reproduction harness.

With `sensors` (the sim process's own models, sim/plant/sensors.py), `sensor_frame()` gives each period what
the sim process would send over PX4's simulator API, on the same schedule (sim/__main__.py SimWorld.frames):
the HIL_SENSOR sample and, when a GPS tick falls in the period, the HIL_GPS sample. An onboard estimator fed
from it in process flies on the same sensor data as in SITL (float64 here, float32 on the wire).
"""

from __future__ import annotations

from fc.contracts.estimator_status import EstimatorStatus, truth_status
from fc.contracts.types import StepOutput, VehicleState
from sim.plant.plant import Plant
from sim.plant.sensors import GpsSample, ImuSample, Sensors


class InProcessSim:
    """One Plant stepped at a physics rate that is an integer multiple of the control rate."""

    __slots__ = ("_alt0", "_dt_phys", "_gps_period_us", "_n_sub", "_period_us", "control_dt_s", "ideal", "plant",
                 "sensors", "steps")

    def __init__(self, plant: Plant, *, control_hz: float = 500.0, physics_hz: float = 1000.0, ideal: bool = False,
                 sensors: Sensors | None = None):
        ratio = physics_hz / control_hz
        n_sub = round(ratio)
        if n_sub < 1 or abs(ratio - n_sub) > 1e-9:
            raise ValueError(
                f"physics rate {physics_hz} Hz must be an integer multiple of the control rate {control_hz} Hz"
            )
        self.plant = plant
        self.ideal = ideal
        self.control_dt_s = 1.0 / control_hz
        self._n_sub = n_sub
        self._dt_phys = 1.0 / physics_hz
        self.steps = 0
        self.sensors = sensors
        self._period_us = round(1e6 / control_hz)
        self._gps_period_us = sensors.gps_period_us if sensors is not None else 0
        self._alt0 = sensors.config.home_alt_m if sensors is not None else 0.0

    @property
    def t_us(self) -> int:
        """Sim time of this period [us] (the HIL_SENSOR's time_usec)."""
        return self.steps * self._period_us

    def sensor_frame(self) -> tuple[ImuSample, GpsSample | None]:
        """This period's HIL_SENSOR sample and HIL_GPS sample (None when no GPS tick falls in it); needs `sensors`."""
        sensors = self.sensors
        assert sensors is not None, "InProcessSim(sensors=...) makes the sensor frames"
        plant = self.plant
        x = plant.raw_state
        q = (x[6], x[7], x[8], x[9])
        w = (x[10], x[11], x[12])
        t_us = self.steps * self._period_us
        gp = self._gps_period_us
        tick = t_us // gp != (t_us - self._period_us) // gp
        p, v = (x[0], x[1], x[2]), (x[3], x[4], x[5])
        f = plant.imu_specific_force_frd(self.control_dt_s)
        if sensors.faulted:  # fc.contracts.faults: at this period's sim time (as sim/__main__.py)
            t_s = t_us * 1e-6
            gps = sensors.faulted_gps(t_s, p, v) if tick else None
            return sensors.faulted_imu(t_s, q, w, f, self._alt0 - x[2]), gps
        return sensors.imu(q, w, f, self._alt0 - x[2]), sensors.gps(p, v) if tick else None

    @property
    def t_s(self) -> float:
        return self.plant.t_s

    def state(self) -> VehicleState:
        """The truth the controller sees this period."""
        return self.plant.state()

    def estimator_status(self) -> EstimatorStatus:
        """The status of the estimate `state()` gives: the truth's (every solution good, exact)."""
        return truth_status(self.plant.t_s)

    def advance(self, out: StepOutput) -> None:
        """Hold the step's rotor commands over one control period of plant steps."""
        motors = out.actuators.motors
        thrust = out.status.thrust_ned_m_s2 if (self.ideal and out.actuators.armed) else None
        self.hold(motors, thrust)

    def hold(self, motors: tuple[float, float, float, float], thrust: tuple[float, float, float] | None = None) -> None:
        """Hold rotor commands over one control period (`thrust`: the ideal harness's thrust vector)."""
        plant_step, dt = self.plant.step, self._dt_phys
        for _ in range(self._n_sub):
            plant_step(motors, dt, thrust)
        self.steps += 1
