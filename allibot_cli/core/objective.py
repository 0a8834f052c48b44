"""An evaluation of one parameter point: K repeats of the episode; its value is the mean speed.

The paper runs every point 3 times and uses the mean speed, to average out sensor noise and
actuator uncertainty. The optimiser maximises that mean (the paper minimises its negative).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from allibot_cli.core.episode import EpisodeResult, run_episode
from allibot_cli.core.params import GaitParams
from allibot_cli.core.plant import Plant


def repeat_seed(base_seed: int, point_index: int, repeat: int) -> int:
    """A 31-bit seed for one repeat, derived from the study's seed; stable across versions."""
    state = np.random.SeedSequence([base_seed, point_index, repeat]).generate_state(1)
    return int(state[0] & 0x7FFFFFFF)


@dataclass
class PointEvaluation:
    point: dict[str, float]
    repeats: list[EpisodeResult]

    @property
    def speeds_cm_s(self) -> list[float]:
        return [r.speed_cm_s for r in self.repeats]

    @property
    def mean_speed_cm_s(self) -> float:
        return mean_speed(self.speeds_cm_s)

    @property
    def sd_speed_cm_s(self) -> float:
        return sd_speed(self.speeds_cm_s)


def mean_speed(speeds: Sequence[float]) -> float:
    finite = [s for s in speeds if math.isfinite(s)]
    return float(np.mean(finite)) if finite else math.nan


def sd_speed(speeds: Sequence[float]) -> float:
    """Sample standard deviation (ddof=1); 0 for a single repeat."""
    finite = [s for s in speeds if math.isfinite(s)]
    return float(np.std(finite, ddof=1)) if len(finite) > 1 else 0.0


def evaluate_point(
    plant: Plant,
    terrain: object,
    point: Mapping[str, float],
    seeds: Sequence[int],
    *,
    done: Mapping[int, EpisodeResult] | None = None,
    on_repeat: Callable[[int, EpisodeResult], None] | None = None,
    on_tick: Callable[[float, float], None] | None = None,
) -> PointEvaluation:
    """Run one repeat per seed, skipping the repeats in ``done`` (index -> stored result).

    ``on_repeat(index, result)`` is called as each repeat completes, before the next starts,
    so a caller can store it: a crash then loses at most the repeat that was running.
    """
    params = GaitParams.from_symbols(point)
    results: list[EpisodeResult] = []
    for k, seed in enumerate(seeds):
        if done and k in done:
            results.append(done[k])
            continue
        result = run_episode(plant, terrain, params, seed, on_tick=on_tick)
        if on_repeat is not None:
            on_repeat(k, result)
        results.append(result)
    return PointEvaluation(dict(point), results)
