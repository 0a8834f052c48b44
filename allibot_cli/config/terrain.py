"""Pydantic models of a terrain file (``configs/terrains/*.yaml``).

Units are in the field names; angles are degrees, lengths metres, times seconds. Every model
forbids unknown keys so that a typo in a file is an error, not a silently ignored setting.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from allibot_cli.core.params import PARAM_SYMBOLS, PARAMS, allowed_range, within_hard_limits


class StrictModel(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Roughness(StrictModel):
    """A seeded random heightfield; zero height means a flat plane.

    Smooth bumps about ``bump_size_m`` across whose heights have a standard deviation of half
    ``bump_height_m``. The field is drawn from ``seed``, not from a run's seed: like the real
    rough floor it is the same ground under every repeat and every gait.
    """

    bump_height_m: float = Field(0.0, ge=0.0, le=0.05)
    bump_size_m: float = Field(0.05, gt=0.0, le=1.0)
    seed: int = Field(0, ge=0)


class Water(StrictModel):
    """Hydrodynamics applied per link every physics step (see ``backends/sim/hydro.py``).

    Linear drag acts in each link's own frame: axial (along the body) is small, lateral and
    vertical are 10-50x larger, as for an elongated swimmer (FARMS uses 30-50x). Without that
    anisotropy body undulation produces no thrust.
    """

    surface_height_m: float = Field(0.12, gt=0.0)
    density_kg_m3: float = Field(1000.0, gt=0.0)
    drag_axial_n_s_m2: float = Field(1.0, ge=0.0)
    drag_lateral_n_s_m2: float = Field(40.0, ge=0.0)
    drag_vertical_n_s_m2: float = Field(40.0, ge=0.0)
    # Roll damping of a link about its long axis, N*m*s per metre of link length.
    roll_drag_n_s: float = Field(0.1, ge=0.0)
    added_mass_lateral: float = Field(0.6, ge=0.0, le=2.0)
    # Legs are thin next to the body; their drag coefficients are scaled by this ratio.
    leg_drag_ratio: float = Field(0.1, ge=0.0, le=1.0)


class Surface(StrictModel):
    friction: float = Field(1.0, gt=0.0, le=3.0)
    slope_deg: float = Field(0.0, ge=-20.0, le=20.0)
    roughness: Roughness = Roughness()
    water: Water | None = None


class Course(StrictModel):
    start_xy_m: tuple[float, float] = (0.0, 0.0)
    start_heading_deg: float = 0.0
    goal_xy_m: tuple[float, float] = (1.0, 0.0)
    acceptance_radius_m: float = Field(0.20, gt=0.0)
    timeout_s: float = Field(60.0, gt=0.0)

    @model_validator(mode="after")
    def _goal_outside_start_circle(self) -> Course:
        dx = self.goal_xy_m[0] - self.start_xy_m[0]
        dy = self.goal_xy_m[1] - self.start_xy_m[1]
        if math.hypot(dx, dy) <= self.acceptance_radius_m:
            raise ValueError(
                f"goal_xy_m {list(self.goal_xy_m)} is within acceptance_radius_m "
                f"{self.acceptance_radius_m} of start_xy_m {list(self.start_xy_m)}; "
                "the goal must lie outside the acceptance circle at the start"
            )
        return self

    @property
    def distance_m(self) -> float:
        return math.dist(self.start_xy_m, self.goal_xy_m)


class Bounds(StrictModel):
    low: float
    high: float


class SearchSpace(StrictModel):
    """Which gait parameters the optimiser tunes, within which bounds; the rest are fixed."""

    tuned: dict[str, Bounds]
    fixed: dict[str, float] = {}

    @model_validator(mode="after")
    def _check(self) -> SearchSpace:
        for group in (self.tuned, self.fixed):
            for symbol in group:
                if symbol not in PARAMS:
                    raise ValueError(
                        f"unknown gait parameter {symbol!r}; allowed: {', '.join(PARAM_SYMBOLS)}"
                    )
        if not self.tuned:
            raise ValueError("tuned must name at least one parameter")
        both = set(self.tuned) & set(self.fixed)
        if both:
            raise ValueError(f"{', '.join(sorted(both))} cannot be both tuned and fixed")
        for symbol, b in self.tuned.items():
            for end in ("low", "high"):
                value = getattr(b, end)
                if not within_hard_limits(symbol, value):
                    raise ValueError(
                        f"tuned.{symbol}.{end} = {value:g} is outside the robot's limits; "
                        f"allowed: {allowed_range(symbol)}"
                    )
            if b.low > b.high:
                raise ValueError(
                    f"tuned.{symbol}: low {b.low:g} is above high {b.high:g}; "
                    "low must not exceed high"
                )
        for symbol, value in self.fixed.items():
            if not within_hard_limits(symbol, value):
                raise ValueError(
                    f"fixed.{symbol} = {value:g} is outside the robot's limits; "
                    f"allowed: {allowed_range(symbol)}"
                )
        return self

    def default_value(self, symbol: str) -> float:
        """The value a parameter takes when nobody sets it: fixed, else mid-bounds."""
        if symbol in self.fixed:
            return self.fixed[symbol]
        if symbol in self.tuned:
            b = self.tuned[symbol]
            return 0.5 * (b.low + b.high)
        return DEFAULT_FIXED[symbol]


# Values for parameters a terrain neither tunes nor fixes.
DEFAULT_FIXED: dict[str, float] = {"A_H": 30.0, "A_K": 25.0, "A_B": 20.0, "T": 3.0, "N_dphi": 1.0}


class Evaluation(StrictModel):
    repeats: int = Field(3, ge=1, le=100)
    control_rate_hz: float = Field(30.0, gt=0.0, le=1000.0)
    fall_limit_deg: float = Field(60.0, gt=0.0, le=180.0)


class Optimiser(StrictModel):
    budget: int = Field(15, ge=1, le=10000)
    seed_points: int = Field(3, ge=1, le=1000)
    deterministic: bool = False
    sampler: Literal["gp", "tpe", "random", "cmaes"] = "gp"

    @model_validator(mode="after")
    def _budget_covers_seed_points(self) -> Optimiser:
        if self.budget < self.seed_points:
            raise ValueError(
                f"budget {self.budget} is smaller than seed_points {self.seed_points}; "
                "the budget must be at least the number of seed points"
            )
        return self


class Guidance(StrictModel):
    """Line-of-sight guidance with PD laws for the body and leg steering offsets.

    Gains map the error angle (rad) to an offset (rad): K_p is dimensionless, K_d in seconds.
    The paper hand-tuned K_p in [0.8, 0.9] and K_d in [0.1, 0.25].
    """

    kp_body: float = Field(0.85, ge=0.0, le=10.0)
    kd_body: float = Field(0.15, ge=0.0, le=10.0)
    kp_legs: float = Field(0.85, ge=0.0, le=10.0)
    kd_legs: float = Field(0.15, ge=0.0, le=10.0)
    body_limit_deg: float = Field(15.0, ge=0.0, le=40.0)
    legs_limit_deg: float = Field(10.0, ge=0.0, le=45.0)


class Noise(StrictModel):
    """What varies between repeats in simulation; every draw comes from the run's seed.

    ``start_position_m`` and ``start_heading_deg``: standard deviations of the start pose
    (per axis); ``friction_rel``: standard deviation of a relative jitter of the friction
    coefficient, drawn once per repeat; ``marker_position_m``: standard deviation of each
    marker coordinate at every camera frame; ``command_latency_s``: a fixed delay of every
    joint command (rounded to physics steps), the radio and the servo's dead time.
    """

    start_position_m: float = Field(0.01, ge=0.0, le=0.5)
    start_heading_deg: float = Field(2.0, ge=0.0, le=180.0)
    friction_rel: float = Field(0.05, ge=0.0, le=0.9)
    marker_position_m: float = Field(0.002, ge=0.0, le=0.1)
    command_latency_s: float = Field(0.0, ge=0.0, le=1.0)


class TerrainConfig(StrictModel):
    name: str
    description: str
    surface: Surface = Surface()
    course: Course = Course()
    search_space: SearchSpace
    baseline: dict[str, float] | None = None
    evaluation: Evaluation = Evaluation()
    optimiser: Optimiser = Optimiser()
    guidance: Guidance = Guidance()
    noise: Noise = Noise()

    @field_validator("name")
    @classmethod
    def _name_is_simple(cls, v: str) -> str:
        if not v or any(c.isspace() or c in "/\\" for c in v):
            raise ValueError(f"name {v!r} must be non-empty, without spaces or slashes")
        return v

    @model_validator(mode="after")
    def _baseline_in_space(self) -> TerrainConfig:
        if self.baseline is None:
            return self
        for symbol, value in self.baseline.items():
            if symbol not in PARAMS:
                raise ValueError(
                    f"baseline.{symbol}: unknown gait parameter; "
                    f"allowed: {', '.join(PARAM_SYMBOLS)}"
                )
            if not within_hard_limits(symbol, value):
                raise ValueError(
                    f"baseline.{symbol} = {value:g} is outside the robot's limits; "
                    f"allowed: {allowed_range(symbol)}"
                )
        return self

    @property
    def is_swimming(self) -> bool:
        return self.surface.water is not None

    def gait_point(self, overrides: dict[str, float] | None = None) -> dict[str, float]:
        """Every gait parameter (config units), from overrides, else fixed, else mid-bounds.

        An override of a tuned parameter must lie within the terrain's bounds; an override
        of any other parameter within the robot's hard limits.
        """
        from allibot_cli.errors import UsageError

        overrides = overrides or {}
        point: dict[str, float] = {}
        for symbol in overrides:
            if symbol not in PARAMS:
                raise UsageError(
                    f"--set {symbol}: no such gait parameter; allowed: {', '.join(PARAM_SYMBOLS)}"
                )
        for symbol in PARAM_SYMBOLS:
            if symbol not in overrides:
                point[symbol] = self.search_space.default_value(symbol)
                continue
            value = float(overrides[symbol])
            bounds = self.search_space.tuned.get(symbol)
            if bounds is not None and not bounds.low <= value <= bounds.high:
                raise UsageError(
                    f"--set {symbol}={value:g} is outside terrain {self.name!r}'s bounds; "
                    f"allowed: [{bounds.low:g}, {bounds.high:g}] {PARAMS[symbol].unit}"
                )
            if not within_hard_limits(symbol, value):
                raise UsageError(
                    f"--set {symbol}={value:g} is outside the robot's limits; "
                    f"allowed: {allowed_range(symbol)}"
                )
            point[symbol] = value
        return point
