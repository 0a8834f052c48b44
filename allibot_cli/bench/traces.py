"""The bench's studies as read back from the storage: each complete trial in trial order."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from allibot_cli.bench.plan import BenchPlan, PlannedStudy
from allibot_cli.tuning.best import PointResult

PointKey = tuple[tuple[str, float], ...]


def point_key(params: Mapping[str, float]) -> PointKey:
    """Identity of a parameter point: the same floats Optuna stored, in a fixed order."""
    return tuple(sorted((k, float(v)) for k, v in params.items()))


@dataclass(frozen=True)
class StudyTrace:
    study: PlannedStudy
    points: tuple[PointResult, ...]  # complete trials, by trial number
    values: tuple[float, ...]  # each trial's value: its mean speed over the repeats, cm/s
    seeds: frozenset[int]  # every repeat seed the study's complete trials used


def load_traces(plan: BenchPlan) -> list[StudyTrace]:
    """Every planned study (sweep, then reference) as stored now."""
    import optuna
    from optuna.trial import TrialState

    from allibot_cli.store import open_store

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    studies = list(plan.studies) + ([plan.reference] if plan.reference else [])
    out = []
    with open_store(plan.request.url) as store:
        storage = store.optuna_storage()
        existing = set(optuna.get_all_study_names(storage))
        for planned in studies:
            if planned.name not in existing:
                out.append(StudyTrace(planned, (), (), frozenset()))
                continue
            study = optuna.load_study(study_name=planned.name, storage=storage)
            trials = sorted(
                study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)),
                key=lambda t: t.number,
            )
            points, values, seeds = [], [], set()
            for t in trials:
                speeds = tuple(
                    float(v)
                    for v in t.user_attrs.get("speeds_cm_s", [t.value])
                    if v is not None and math.isfinite(v)
                )
                points.append(PointResult(t.number, dict(t.params), speeds))
                values.append(float(t.value))
                seeds.update(int(s) for s in t.user_attrs.get("seeds", []))
            out.append(StudyTrace(planned, tuple(points), tuple(values), frozenset(seeds)))
    return out
