"""The scoring of a bench, on hand-made studies (the real-simulator run is in tests/cli)."""

import pytest

from allibot_cli.bench.analysis import BenchError, analyse, points_to_reevaluate
from allibot_cli.bench.plan import BenchRequest, make_plan
from allibot_cli.bench.reevaluation import Reevaluation
from allibot_cli.bench.traces import StudyTrace, point_key
from allibot_cli.tuning.best import PointResult


def plan():
    return make_plan(
        BenchRequest(
            terrain="flat-high-friction",
            url="sqlite:///unused.db",
            budgets=(3, 5),
            seed_points=(3,),
            samplers=("gp", "random"),
            seeds=2,
            repeats=1,
        )
    )


def trace(study, speeds):
    points = tuple(
        PointResult(i, {"A_K": 10.0 + i + 10 * study.seed, "A_B": 5.0, "T": 3.0}, (v,))
        for i, v in enumerate(speeds)
    )
    return StudyTrace(study, points, tuple(speeds), frozenset({study.seed}))


def test_first_b_trials_answer_budget_b_and_reevaluation_scores_the_choice():
    p = plan()
    runs = {
        "gp": ([1.0, 4.0, 2.0, 8.0, 3.0], [2.0, 2.5, 1.0, 1.0, 6.0]),
        "random": ([1.0, 1.5, 0.5, 2.0, 1.0], [3.0, 1.0, 1.0, 1.0, 1.0]),
    }
    traces = [trace(s, runs[s.sampler][s.seed]) for s in p.studies]
    to_measure = points_to_reevaluate(p, traces)
    assert len(to_measure) == len({point_key(x) for x in to_measure})
    # The re-evaluation halves every point's speed except the gp seed-0 trial 1 point.
    reevals = {}
    for n, params in enumerate(to_measure):
        source = next(pt for t in traces for pt in t.points if pt.params == params)
        factor = 1.0 if (params["A_K"], source.mean_cm_s) == (11.0, 4.0) else 0.5
        reevals[point_key(params)] = Reevaluation(n, params, (factor * source.mean_cm_s,), (99,))
    result = analyse(p, traces, reevals)

    ref = result["reference"]
    assert ref["speed_cm_s"] == 4.0  # gp seed 0, trial 1, held up; the lucky 8.0 halved to 4.0
    assert ref["best_trial_mean_cm_s"] == 8.0
    gp0 = next(s for s in result["studies"] if s["name"].endswith("gp/ks3/seed0"))
    at3, at5 = gp0["budgets"]
    assert (at3["chosen_trial"], at5["chosen_trial"]) == (1, 3)  # trial 3 is not in the first 3
    assert (at3["fraction"], at5["fraction"]) == (1.0, 1.0)
    assert at5["best_observed_fraction"] == 2.0
    assert (at3["evaluations_to_target"], at5["evaluations_to_target"]) == (2, 2)
    rows = {(r["sampler"], r["budget"]): r for r in result["summary"]}
    assert rows[("gp", 5)]["fraction"]["median"] == pytest.approx((1.0 + 0.75) / 2)
    assert rows[("random", 3)]["median_evaluations_to_target"] is None
    assert rows[("random", 3)]["seed_points"] is None
    assert result["recommendation"]["sampler"] == "gp"
    assert result["recommendation"]["seed_points"] == 3
    assert all(len(c["median"]) == 5 for c in result["curves"])


def test_no_forward_speed_cannot_be_scored():
    p = plan()
    traces = [trace(s, [-1.0, -2.0, -1.5, -1.0, -3.0]) for s in p.studies]
    reevals = {
        point_key(x): Reevaluation(n, x, (-1.0,), (99,))
        for n, x in enumerate(points_to_reevaluate(p, traces))
    }
    with pytest.raises(BenchError, match="need a positive speed"):
        analyse(p, traces, reevals)
