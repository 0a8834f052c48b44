"""The robust best resists a lucky noisy repeat; the best observed does not."""

from __future__ import annotations

import math

from allibot_cli.tuning.best import PointResult, best_points


def test_consistent_point_beats_a_lucky_noisy_one():
    lucky = PointResult(0, {"T": 2.0}, (10.0, 2.0, 9.0))  # mean 7.0
    steady = PointResult(1, {"T": 3.0}, (6.5, 6.6, 6.4))  # mean 6.5
    slow = PointResult(2, {"T": 4.0}, (3.0, 3.5, 2.5))
    best = best_points([lucky, steady, slow])
    assert best.best_observed.trial_number == 0
    assert best.robust_best.trial_number == 1
    assert best.robust_best.lcb_cm_s < best.robust_best.mean_cm_s


def test_a_single_lucky_repeat_is_judged_by_the_study_noise():
    once = PointResult(0, {"T": 2.0}, (7.3,))  # a little above, measured once
    thrice = PointResult(1, {"T": 3.0}, (7.0, 7.6, 6.4))
    best = best_points([once, thrice])
    assert best.best_observed.trial_number == 0
    assert best.robust_best.trial_number == 1
    assert math.isclose(best.pooled_sd_cm_s, 0.6)


def test_without_repeats_both_criteria_agree():
    points = [PointResult(i, {"T": float(i)}, (float(v),)) for i, v in enumerate([3, 9, 5])]
    best = best_points(points)
    assert best.pooled_sd_cm_s == 0.0
    assert best.best_observed.trial_number == best.robust_best.trial_number == 1
