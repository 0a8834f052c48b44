"""--enqueue and --warm-start-from put given points first, once."""

from __future__ import annotations

import optuna
import pytest

from allibot_cli.store import storage_url
from allibot_cli.tuning import TuneOptions, TuneRequest, best_points, point_results, tune
from tests.tuning.course import short_course
from tests.tuning.invariants import assert_study_consistent


@pytest.mark.slow
def test_baseline_and_the_best_of_another_study_come_first(cli, tmp_path):
    course = short_course(tmp_path)
    url = storage_url(tmp_path / "t.db")
    tune(TuneRequest(str(course), "sim", url, "in-sim", TuneOptions(budget=4, seed_points=3)))
    source = optuna.load_study(study_name="in-sim", storage=url)
    ranked = sorted(best_points(point_results(source)).points, key=lambda p: -p.lcb_cm_s)

    args = ("tune", "--terrain", str(course), "--db", "t.db", "--study", "on-robot")
    args += ("--enqueue", "baseline", "--warm-start-from", "in-sim", "--top", "2")
    proc = cli(*args, "--budget", "4")
    assert proc.returncode == 0, proc.stderr
    study = assert_study_consistent(url, "on-robot", budget=4, repeats=1)
    first = study.trials[:3]
    assert first[0].params == {"A_K": 20.0, "A_B": 15.0, "T": 4.0}  # the terrain's baseline
    assert first[0].user_attrs["origin"] == "baseline"
    assert [t.params for t in first[1:]] == [ranked[0].params, ranked[1].params]
    assert first[1].user_attrs["origin"] == f"warm start from in-sim trial {ranked[0].trial_number}"

    # Again, with a larger budget: the points are in the study already, not queued twice.
    proc = cli(*args, "--budget", "5")
    assert proc.returncode == 0, proc.stderr
    study = assert_study_consistent(url, "on-robot", budget=5, repeats=1)
    assert "origin" not in study.trials[4].user_attrs  # proposed by the sampler


def test_warm_start_from_a_missing_study(cli, tmp_path):
    course = short_course(tmp_path)
    proc = cli("tune", "--terrain", str(course), "--db", "t.db", "--warm-start-from", "nope")
    assert proc.returncode == 2
    assert "--warm-start-from 'nope': no such study" in proc.stderr
    assert optuna.get_all_study_names(storage_url(tmp_path / "t.db")) == []  # none created
