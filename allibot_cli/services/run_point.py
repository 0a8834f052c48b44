"""Run one gait point on one terrain with any backend: what `allibot run` calls.

Builds the plant through the backend entry points, runs K repeats through the shared episode
loop (``core.objective.evaluate_point``) with repeat seeds derived from one base seed, and
always closes the plant. Ctrl-C ends the running repeat (the loop stops the plant) and returns
what was done, flagged ``interrupted``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from allibot_cli.backends import load_backend
from allibot_cli.config import load_terrain
from allibot_cli.core.episode import EpisodeResult, RepeatInterrupted
from allibot_cli.core.objective import evaluate_point, mean_speed, repeat_seed, sd_speed
from allibot_cli.errors import UsageError


@dataclass
class PointRun:
    terrain: str
    backend: str
    point: dict[str, float]
    base_seed: int
    repeats: list[EpisodeResult] = field(default_factory=list)
    interrupted: bool = False

    @property
    def mean_speed_cm_s(self) -> float:
        return mean_speed([r.speed_cm_s for r in self.repeats])

    @property
    def sd_speed_cm_s(self) -> float:
        return sd_speed([r.speed_cm_s for r in self.repeats])

    def to_json(self) -> dict[str, Any]:
        """The stable JSON form of `allibot run --json` (NaN becomes null)."""

        def num(x: float) -> float | None:
            return x if math.isfinite(x) else None

        return {
            "terrain": self.terrain,
            "backend": self.backend,
            "point": self.point,
            "seed": self.base_seed,
            "repeats": [
                {
                    "outcome": r.outcome,
                    "travel_time_s": num(r.travel_time_s),
                    "progress_m": num(r.progress_m),
                    "distance_m": num(r.distance_m),
                    "speed_cm_s": num(r.speed_cm_s),
                    "seed": r.seed,
                    "message": r.message,
                }
                for r in self.repeats
            ],
            "mean_speed_cm_s": num(self.mean_speed_cm_s),
            "sd_speed_cm_s": num(self.sd_speed_cm_s),
            "interrupted": self.interrupted,
        }


def run_point(
    backend: str,
    terrain: str,
    overrides: Mapping[str, float],
    *,
    repeats: int | None = None,
    seed: int = 0,
    backend_options: Mapping[str, Any] | None = None,
    on_repeat: Callable[[int, EpisodeResult], None] | None = None,
    on_tick: Callable[[int, float, float], None] | None = None,
) -> PointRun:
    """K repeats of one point; ``on_tick(repeat_index, t, distance_left)`` for progress bars."""
    if repeats is not None and repeats < 1:
        raise UsageError(f"--repeats {repeats}: must be at least 1")
    if seed < 0:
        raise UsageError(f"--seed {seed}: must be a non-negative integer")
    cfg = load_terrain(terrain)
    point = cfg.gait_point(dict(overrides))
    k = repeats if repeats is not None else cfg.evaluation.repeats
    seeds = [repeat_seed(seed, 0, i) for i in range(k)]
    plant = load_backend(backend).create_plant(cfg, **dict(backend_options or {}))
    run = PointRun(terrain=cfg.name, backend=backend, point=point, base_seed=seed)
    current = 0

    def record(index: int, result: EpisodeResult) -> None:
        nonlocal current
        run.repeats.append(result)
        current = index + 1
        if on_repeat is not None:
            on_repeat(index, result)

    def tick(t: float, left: float) -> None:
        if on_tick is not None:
            on_tick(current, t, left)

    try:
        evaluate_point(plant, cfg, point, seeds, on_repeat=record, on_tick=tick)
    except RepeatInterrupted as exc:
        run.repeats.append(exc.result)
        run.interrupted = True
    except KeyboardInterrupt:  # between repeats: the plant is idle, nothing is lost
        run.interrupted = True
    finally:
        plant.close()
    return run
