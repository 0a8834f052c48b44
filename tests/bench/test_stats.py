import math

import numpy as np

from allibot_cli.bench.stats import (
    Quartiles,
    best_so_far,
    evaluations_to_reach,
    median_or_none,
    recommend,
)


def test_best_so_far_ignores_failures():
    np.testing.assert_array_equal(best_so_far([1.0, math.nan, 0.5, 2.0]), [1.0, 1.0, 1.0, 2.0])


def test_evaluations_to_reach():
    assert evaluations_to_reach([1, 3, 2, 5], 2.5) == 2
    assert evaluations_to_reach([1, 1], 2.0) is None


def test_quartiles():
    q = Quartiles.of([1, 2, 3, 4, 5, math.nan])
    assert (q.median, q.q1, q.q3, q.n) == (3.0, 2.0, 4.0, 5)


def test_median_counts_the_studies_that_never_got_there():
    assert median_or_none([3, 5, None]) == 5.0
    assert median_or_none([3, None, None]) is None


def test_recommend_levelling_budget_and_seed_points():
    curve = {10: 0.70, 15: 0.85, 20: 0.86, 30: 0.90}
    fractions = {(3, b): f for b, f in curve.items()}
    fractions.update({(5, b): f - 0.05 for b, f in curve.items()})
    fractions[(5, 15)] = 0.70  # K_S = 5 still climbing at 15 and 20
    fractions[(5, 20)] = 0.80
    rec = recommend(fractions, gain_threshold=0.02)
    assert (rec.budget, rec.seed_points) == (20, 3)
    assert rec.median_fraction == 0.86
    assert "2%" in rec.rule
