"""A simple battery for SITL telemetry: 4S LiPo, current from thrust, voltage from charge. Pure."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Battery:
    """Charge integrated on the fc's clock; current = idle + k (thrust / hover thrust)^1.5 while armed."""

    capacity_mah: float = 5000.0
    cells: int = 4
    idle_a: float = 0.5
    hover_a: float = 18.0
    consumed_mah: float = 0.0
    current_a: float = 0.0
    _t_s: float | None = None

    def update(self, t_s: float, armed: bool, thrust_n: float, hover_n: float) -> None:
        if self._t_s is not None and t_s > self._t_s:
            dt = t_s - self._t_s
            load = max(0.0, thrust_n / hover_n) if armed and hover_n > 0.0 else 0.0
            self.current_a = self.idle_a + (self.hover_a * load**1.5 if armed else 0.0)
            self.consumed_mah += self.current_a * dt / 3.6
        self._t_s = t_s

    @property
    def remaining(self) -> float:
        """State of charge in [0, 1]."""
        return max(0.0, 1.0 - self.consumed_mah / self.capacity_mah)

    @property
    def voltage_v(self) -> float:
        """Open-circuit cell curve 3.5 .. 4.2 V, minus a 15 mOhm pack sag."""
        return self.cells * (3.5 + 0.7 * self.remaining) - 0.015 * self.current_a
