"""Pure statistics of a sampler sweep: fractions of the reference, quartiles, recommendations.

A study run to budget B also answers every smaller budget b: none of the samplers allibot
offers (GP, TPE, random, CMA-ES) looks at the budget when it proposes a point, so the first b
trials of a budget-B study are distributed exactly as a budget-b study. Seed points (K_S) do
change the sequence, so every K_S is its own set of studies.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np


def best_so_far(values: Sequence[float]) -> np.ndarray:
    """Running maximum, NaN (failed evaluations) ignored; -inf before the first finite value."""
    arr = np.asarray(values, dtype=float)
    return np.fmax.accumulate(np.where(np.isfinite(arr), arr, -np.inf))


def evaluations_to_reach(values: Sequence[float], target: float) -> int | None:
    """1-based number of evaluations until the best so far first reaches ``target``."""
    hits = np.nonzero(best_so_far(values) >= target)[0]
    return int(hits[0]) + 1 if len(hits) else None


@dataclass(frozen=True)
class Quartiles:
    median: float
    q1: float
    q3: float
    n: int

    @classmethod
    def of(cls, values: Sequence[float]) -> Quartiles:
        finite = np.asarray([v for v in values if v is not None and math.isfinite(v)])
        if finite.size == 0:
            return cls(math.nan, math.nan, math.nan, 0)
        q1, med, q3 = np.percentile(finite, [25, 50, 75])
        return cls(float(med), float(q1), float(q3), int(finite.size))

    def to_dict(self) -> dict[str, float | int]:
        return {"median": self.median, "q1": self.q1, "q3": self.q3, "n": self.n}


def median_or_none(values: Sequence[int | None]) -> float | None:
    """Median of the studies that got there; None if fewer than half did."""
    reached = [v for v in values if v is not None]
    if len(reached) * 2 < len(values) or not reached:
        return None
    # Studies that never reached count as +inf, so the median is honest about them.
    padded = sorted(reached) + [math.inf] * (len(values) - len(reached))
    med = float(np.median(padded))
    return med if math.isfinite(med) else None


@dataclass(frozen=True)
class Recommendation:
    budget: int
    seed_points: int
    rule: str
    median_fraction: float


def recommend(
    median_fraction: Mapping[tuple[int, int], float],
    gain_threshold: float = 0.02,
) -> Recommendation:
    """The smallest budget whose median gain over the next smaller budget is under a threshold.

    ``median_fraction[(seed_points, budget)]`` is the median fraction of the reference reached
    by the sampler under study. For each K_S the budgets are walked upwards; the first budget
    whose gain over its predecessor is below ``gain_threshold`` (in fractions of the reference)
    is where the curve has levelled off, as in the paper's narrowing from 10-50 to 15. Among
    the K_S values, the one whose stopping budget is smallest wins, ties broken by the higher
    median fraction there.
    """
    by_ks: dict[int, list[tuple[int, float]]] = {}
    for (ks, budget), frac in median_fraction.items():
        by_ks.setdefault(ks, []).append((budget, frac))
    candidates: list[tuple[int, float, int]] = []
    for ks, rows in by_ks.items():
        rows.sort()
        chosen_budget, chosen_frac = rows[-1]
        for (_b_prev, f_prev), (b, f) in itertools.pairwise(rows):
            gain = f - f_prev
            if math.isfinite(gain) and gain < gain_threshold:
                # Going from the smaller budget to b gained little: the curve has levelled.
                chosen_budget, chosen_frac = b, f
                break
        candidates.append((chosen_budget, -chosen_frac, ks))
    if not candidates:
        raise ValueError("no budgets to recommend from")
    budget, neg_frac, ks = min(candidates)
    rule = (
        f"the smallest budget whose median fraction of the reference gains less than "
        f"{gain_threshold:.0%} over the next smaller budget; among K_S, the smallest such "
        "budget, ties to the higher median"
    )
    return Recommendation(budget=budget, seed_points=ks, rule=rule, median_fraction=-neg_frac)
