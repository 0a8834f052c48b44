"""Every sampler runs a study; the same seed gives the same study, bit for bit."""

from __future__ import annotations

import optuna
import pytest

from allibot_cli.store import storage_url
from allibot_cli.tuning import TuneOptions, TuneRequest, tune
from tests.tuning.course import short_course
from tests.tuning.invariants import assert_study_consistent


@pytest.mark.slow
@pytest.mark.parametrize("sampler", ["tpe", "random", "cmaes"])
def test_each_sampler_completes_a_study(tmp_path, sampler):
    url = storage_url(tmp_path / "t.db")
    options = TuneOptions(budget=4, seed_points=2, sampler=sampler)
    result = tune(TuneRequest(str(short_course(tmp_path)), "sim", url, options=options))
    assert result.complete == 4 and result.settings.sampler == sampler
    study = assert_study_consistent(url, "short-course-sim", budget=4, repeats=1)
    assert study.user_attrs["sampler"] == sampler
    assert len({tuple(t.params.values()) for t in study.trials}) == 4


@pytest.mark.slow
def test_the_same_seed_gives_the_same_study(tmp_path):
    course = short_course(tmp_path)

    def run(name: str, seed: int) -> list[tuple[dict, float]]:
        url = storage_url(tmp_path / f"{name}.db")
        options = TuneOptions(budget=4, seed_points=3, seed=seed)
        tune(TuneRequest(str(course), "sim", url, options=options))
        trials = optuna.load_study(study_name="short-course-sim", storage=url).trials
        return [(t.params, t.value) for t in trials]

    first, again, other = run("a", 7), run("b", 7), run("c", 8)
    assert first == again  # GP proposal included: trial 3 comes from the model
    assert [p for p, _ in first] != [p for p, _ in other]
