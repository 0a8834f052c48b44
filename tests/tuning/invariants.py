"""What "nothing lost, nothing doubled" means for a study, checked on the database itself."""

from __future__ import annotations

import math
from collections import Counter

import optuna
from optuna.trial import TrialState

from allibot_cli.store import MEASURED_OUTCOMES, open_store, runs_of_study


def assert_study_consistent(url: str, study_name: str, budget: int, repeats: int) -> optuna.Study:
    """Exactly ``budget`` complete trials, each backed by ``repeats`` measured run rows of its
    own; no run row that no trial accounts for; no repeat of a point measured twice."""
    study = optuna.load_study(study_name=study_name, storage=url)
    trials = study.get_trials(deepcopy=False)
    states = Counter(t.state for t in trials)
    assert states[TrialState.COMPLETE] == budget, states
    assert states[TrialState.RUNNING] == 0 and states[TrialState.WAITING] == 0, states

    with open_store(url, upgrade=False) as store, store.session() as session:
        rows = {r.id: r for r in runs_of_study(session, study_name)}
        by_number = {t.number: t for t in trials}
        accounted: set[int] = set()
        for t in trials:
            if t.state != TrialState.COMPLETE:
                continue
            ids = t.user_attrs["run_ids"]
            assert len(ids) == repeats and len(set(ids)) == repeats, (t.number, ids)
            speeds = []
            for k, run_id in enumerate(ids):
                row = rows[run_id]
                assert row.trial_number == t.number and row.repeat_index == k
                assert row.point_number == t.user_attrs["point_number"]
                assert row.outcome in MEASURED_OUTCOMES
                assert all(math.isclose(row.params[p], v) for p, v in t.params.items())
                assert row.seed == t.user_attrs["seeds"][k]
                speeds.append(row.speed_cm_s)
            assert math.isclose(t.value, sum(speeds) / len(speeds), rel_tol=1e-9)
            assert t.user_attrs["speeds_cm_s"] == speeds
            accounted.update(ids)
        for row in rows.values():
            if row.id in accounted:
                continue
            # Only a repeat cut short by Ctrl-C may stay outside a complete trial.
            assert row.outcome == "aborted", row
            assert by_number[row.trial_number].state == TrialState.FAIL, row
        measured = Counter(
            (r.point_number, r.repeat_index)
            for r in rows.values()
            if r.outcome in MEASURED_OUTCOMES
        )
        assert max(measured.values()) == 1, measured
        assert len(measured) == budget * repeats
    return study
