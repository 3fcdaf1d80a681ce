"""In-process simulator: the same FlightController and the Plant in one process, no sockets, no sleeps.

Deterministic and faster than real time: each control period takes one truth sample, one
`FlightController.step`, and `physics_hz / control_rate_hz` plant steps with the commands held (ZOH).
With `ideal=True` translation follows the FC's raw commanded thrust vector (control.md 2.7), the
paper-reproduction harness; the default is the physical cascade, the only mode over MAVLink.
"""

from __future__ import annotations

from fc.controller import FlightController
from fc.types import Reference, StepOutput, VehicleState
from sim.plant import Plant


class InProcessSim:
    """Couples one FlightController with one Plant at fixed control and physics rates."""

    __slots__ = ("_dt_phys", "_n_sub", "fc", "ideal", "plant", "steps")

    def __init__(self, fc: FlightController, plant: Plant, *, physics_hz: float = 1000.0, ideal: bool = False):
        control_hz = fc.cfg.control_rate_hz
        ratio = physics_hz / control_hz
        n_sub = round(ratio)
        if n_sub < 1 or abs(ratio - n_sub) > 1e-9:
            raise ValueError(
                f"physics rate {physics_hz} Hz must be an integer multiple of the control rate {control_hz} Hz"
            )
        self.fc = fc
        self.plant = plant
        self.ideal = ideal
        self._n_sub = n_sub
        self._dt_phys = 1.0 / physics_hz
        self.steps = 0

    @property
    def t_s(self) -> float:
        return self.plant.t_s

    def state(self) -> VehicleState:
        """The truth the FC sees this period (HIL_STATE_QUATERNION over MAVLink)."""
        return self.plant.state()

    def step(self, ref: Reference, armed: bool = True) -> StepOutput:
        """One control period: FC step on the current truth, then the plant steps with the command held."""
        out = self.fc.step(self.plant.state(), ref, armed)
        motors = out.actuators.motors
        thrust = out.status.thrust_ned_m_s2 if (self.ideal and armed) else None
        plant_step, dt = self.plant.step, self._dt_phys
        for _ in range(self._n_sub):
            plant_step(motors, dt, thrust)
        self.steps += 1
        return out
