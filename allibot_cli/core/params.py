"""Gait parameters: their symbols, units, hard limits, and the SI value object the gait reads.

Configs, the CLI and the optimiser speak in symbols with degrees and seconds
(``A_K=29``, ``T=3.06``); the gait works in radians and seconds through :class:`GaitParams`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from allibot_cli.robot import BODY_LIMIT_DEG, HIP_LIMIT_DEG, KNEE_LIMIT_DEG


@dataclass(frozen=True)
class ParamSpec:
    symbol: str
    meaning: str
    unit: str
    hard_low: float
    hard_high: float
    low_inclusive: bool = True


PARAMS: dict[str, ParamSpec] = {
    "A_H": ParamSpec("A_H", "hip amplitude", "deg", 0.0, HIP_LIMIT_DEG),
    "A_K": ParamSpec("A_K", "knee amplitude", "deg", 0.0, KNEE_LIMIT_DEG),
    "A_B": ParamSpec("A_B", "body amplitude", "deg", 0.0, BODY_LIMIT_DEG),
    "T": ParamSpec("T", "gait period", "s", 0.0, 60.0, low_inclusive=False),
    "N_dphi": ParamSpec("N_dphi", "head-to-tail phase lag of the body wave", "cycles", -2.0, 2.0),
}
PARAM_SYMBOLS: tuple[str, ...] = tuple(PARAMS)


def allowed_range(symbol: str) -> str:
    spec = PARAMS[symbol]
    left = "[" if spec.low_inclusive else "("
    return f"{left}{spec.hard_low:g}, {spec.hard_high:g}] {spec.unit}"


def within_hard_limits(symbol: str, value: float) -> bool:
    spec = PARAMS[symbol]
    above_low = value >= spec.hard_low if spec.low_inclusive else value > spec.hard_low
    return math.isfinite(value) and above_low and value <= spec.hard_high


@dataclass(frozen=True)
class GaitParams:
    """One point of gait parameter space, in SI units (rad, s, cycles)."""

    hip_amplitude_rad: float
    knee_amplitude_rad: float
    body_amplitude_rad: float
    period_s: float
    body_phase_lag_cycles: float

    @classmethod
    def from_symbols(cls, values: Mapping[str, float]) -> GaitParams:
        """From a full mapping of symbols in config units (deg, s, cycles)."""
        return cls(
            hip_amplitude_rad=math.radians(values["A_H"]),
            knee_amplitude_rad=math.radians(values["A_K"]),
            body_amplitude_rad=math.radians(values["A_B"]),
            period_s=float(values["T"]),
            body_phase_lag_cycles=float(values["N_dphi"]),
        )

    def to_symbols(self) -> dict[str, float]:
        return {
            "A_H": math.degrees(self.hip_amplitude_rad),
            "A_K": math.degrees(self.knee_amplitude_rad),
            "A_B": math.degrees(self.body_amplitude_rad),
            "T": self.period_s,
            "N_dphi": self.body_phase_lag_cycles,
        }
