import pytest

from allibot_cli.bench.plan import BenchRequest, make_plan, parse_int_list, parse_samplers
from allibot_cli.errors import UsageError


def request(**kw) -> BenchRequest:
    fields = dict(
        terrain="flat-high-friction",
        url="sqlite:///unused.db",
        budgets=(10, 15),
        seed_points=(3, 5),
        samplers=("gp", "tpe", "random"),
        seeds=4,
    )
    return BenchRequest(**{**fields, **kw})


def test_every_sampler_and_seed_points_gets_its_seeds_random_once():
    plan = make_plan(request())
    names = [s.name for s in plan.studies]
    assert len(names) == len(set(names)) == 2 * 2 * 4 + 4
    assert all(s.budget == 15 for s in plan.studies), "each study runs to the largest budget"
    assert [s.seed for s in plan.studies_of("gp", 5)] == [0, 1, 2, 3]
    assert plan.studies_of("random", 3) == plan.studies_of("random", 5)
    assert plan.repeats == 3  # the terrain's, as tune would use
    assert plan.reference is None
    assert plan.recommended_sampler == "gp"


def test_names_change_with_what_changes_a_study():
    a, b = make_plan(request()), make_plan(request(repeats=1))
    assert not {s.name for s in a.studies} & {s.name for s in b.studies}
    assert a.reevaluation_study == b.reevaluation_study  # re-evaluations do not depend on K
    assert make_plan(request(reference_trials=50)).reference.budget == 50


def test_lists_parse_and_bad_values_are_refused():
    assert parse_int_list("15, 10,15", "--budgets") == (10, 15)
    assert parse_samplers("gp,random,gp") == ("gp", "random")
    with pytest.raises(UsageError, match="'ten' is not a whole number"):
        parse_int_list("ten", "--budgets")
    with pytest.raises(UsageError, match="below the minimum"):
        parse_int_list("0,5", "--seed-points")
    with pytest.raises(UsageError, match="allowed: gp, tpe, random, cmaes"):
        parse_samplers("gp,bo")
    with pytest.raises(UsageError, match="--seeds 0"):
        make_plan(request(seeds=0))
    with pytest.raises(UsageError, match="smaller than --seed-points 5"):
        make_plan(request(budgets=(4, 15)))
