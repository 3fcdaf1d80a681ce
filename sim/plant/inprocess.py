"""In-process simulator: the plant and its clock for a controller in the same process. Pure.

No sockets, no sleeps, deterministic and faster than real time. Each control period the caller reads
`state()` (the truth, as HIL_STATE_QUATERNION carries it; `estimator_status()` is its status), runs its controller
(the FlightController, or for the paper comparison its Cascade alone), and hands the StepOutput to `advance`, which
holds the commands for `physics_hz / control_hz` plant steps (ZOH). With `ideal=True` translation follows the
controller's raw commanded thrust vector (control.md 2.7), the paper-reproduction harness.
"""

from __future__ import annotations

from fc.contracts.estimator_status import EstimatorStatus, truth_status
from fc.contracts.types import StepOutput, VehicleState
from sim.plant.plant import Plant


class InProcessSim:
    """One Plant stepped at a physics rate that is an integer multiple of the control rate."""

    __slots__ = ("_dt_phys", "_n_sub", "control_dt_s", "ideal", "plant", "steps")

    def __init__(self, plant: Plant, *, control_hz: float = 500.0, physics_hz: float = 1000.0, ideal: bool = False):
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
        plant_step, dt = self.plant.step, self._dt_phys
        for _ in range(self._n_sub):
            plant_step(motors, dt, thrust)
        self.steps += 1
