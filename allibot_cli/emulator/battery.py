"""A 2S LiPo pack feeding the Alli-bot's twelve servos, for the STATUS battery voltage.

Deterministic: state of charge falls with the current drawn, and the terminal voltage is the
open-circuit voltage at that charge minus the drop across the pack's internal resistance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Open-circuit voltage of one LiPo cell against state of charge (typical discharge curve).
_SOC = np.array([0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0])
_CELL_OCV_V = np.array([3.27, 3.61, 3.69, 3.73, 3.77, 3.79, 3.82, 3.87, 3.92, 3.98, 4.06, 4.20])


@dataclass
class BatteryModel:
    cells: int = 2
    capacity_mah: float = 2200.0
    internal_resistance_ohm: float = 0.06
    idle_current_a: float = 0.3  # controller, radio, servos holding the safe pose
    walking_current_a: float = 3.5  # twelve servos following a gait
    low_cell_v: float = 3.5  # under load; below this the robot reports LOW_BATTERY
    state_of_charge: float = 1.0
    current_a: float = 0.3

    def update(self, dt_s: float, walking: bool) -> None:
        """Draw current for ``dt_s`` seconds."""
        self.current_a = self.walking_current_a if walking else self.idle_current_a
        used_mah = self.current_a * max(dt_s, 0.0) * 1000.0 / 3600.0
        self.state_of_charge = max(0.0, self.state_of_charge - used_mah / self.capacity_mah)

    @property
    def voltage_v(self) -> float:
        ocv = self.cells * float(np.interp(self.state_of_charge, _SOC, _CELL_OCV_V))
        return max(0.0, ocv - self.current_a * self.internal_resistance_ohm)

    @property
    def voltage_mv(self) -> int:
        return min(65535, round(self.voltage_v * 1000.0))

    @property
    def low(self) -> bool:
        return self.voltage_v < self.cells * self.low_cell_v
