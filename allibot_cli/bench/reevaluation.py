"""Final re-evaluation of the chosen points, with fresh seeds, as a study of its own.

A study's best trial is partly luck: with a few noisy repeats, the top mean is biased upwards
(the winner's curse). So each chosen point is measured again, ``--reevaluate-repeats`` times,
with repeat seeds the sweep never used, and that mean scores the choice.

The re-evaluations are trials of one Optuna study (``.../reeval-r<R>``), run through
:func:`allibot_cli.tuning.tune` with every point enqueued: the runs are stored as allibot runs,
interrupted work resumes, the study's seed is distinct from every sweep study's, and a point
already in the study (chosen at several budgets, or by an earlier bench run) is measured once.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from allibot_cli.bench.plan import BACKEND, REEVALUATION_SEED, BenchPlan
from allibot_cli.bench.traces import PointKey, point_key
from allibot_cli.tuning.best import PointResult

Emit = Callable[[dict[str, Any]], None]


@dataclass(frozen=True)
class Reevaluation:
    trial_number: int
    params: dict[str, float]
    speeds_cm_s: tuple[float, ...]
    seeds: tuple[int, ...]

    @property
    def mean_cm_s(self) -> float:
        return PointResult(self.trial_number, self.params, self.speeds_cm_s).mean_cm_s


def _stored_points(url: str, study_name: str) -> tuple[list[dict[str, float]], set[PointKey]]:
    """Points the study holds or will evaluate again, and those it could not measure."""
    import optuna
    from optuna.trial import TrialState

    from allibot_cli.store import open_store
    from allibot_cli.tuning.recovery import FAIL_REASON_ATTR, RETRIED_FAILURES

    with open_store(url) as store:
        storage = store.optuna_storage()
        if study_name not in optuna.get_all_study_names(storage):
            return [], set()
        study = optuna.load_study(study_name=study_name, storage=storage)
        held, unmeasurable = [], set()
        for t in study.get_trials(deepcopy=False):
            if not t.params:
                continue
            reason = t.user_attrs.get(FAIL_REASON_ATTR)
            if t.state == TrialState.FAIL and reason not in RETRIED_FAILURES:
                unmeasurable.add(point_key(t.params))
                continue
            held.append(dict(t.params))
        return held, unmeasurable


def reevaluate(
    plan: BenchPlan,
    points: Sequence[dict[str, float]],
    emit: Emit | None = None,
) -> Any:
    """Measure every point not yet in the re-evaluation study; returns tune's result."""
    from allibot_cli.tuning import TuneOptions, TuneRequest, tune

    held, unmeasurable = _stored_points(plan.request.url, plan.reevaluation_study)
    keys = {point_key(p) for p in held} | unmeasurable
    new = []
    for p in points:
        k = point_key(p)
        if k not in keys:
            keys.add(k)
            new.append(p)
    request = TuneRequest(
        terrain=plan.request.terrain,
        backend=BACKEND,
        url=plan.request.url,
        study_name=plan.reevaluation_study,
        options=TuneOptions(
            budget=max(1, len(keys - unmeasurable)),
            seed_points=1,
            repeats=plan.request.reevaluate_repeats,
            sampler="random",  # never asked: every trial of this study is an enqueued point
            seed=REEVALUATION_SEED,
        ),
        workers=plan.request.workers,
        enqueue=tuple((_describe(p), dict(p)) for p in new),
    )
    if emit is not None:
        emit({"type": "reevaluate", "new": len(new), "total": len(keys)})
    return tune(request, on_event=emit)


def _describe(point: dict[str, float]) -> str:
    return ",".join(f"{k}={v!r}" for k, v in sorted(point.items()))


def load_reevaluations(url: str, study_name: str) -> dict[PointKey, Reevaluation]:
    import optuna
    from optuna.trial import TrialState

    from allibot_cli.store import open_store

    out: dict[PointKey, Reevaluation] = {}
    with open_store(url) as store:
        storage = store.optuna_storage()
        if study_name not in optuna.get_all_study_names(storage):
            return out
        study = optuna.load_study(study_name=study_name, storage=storage)
        for t in sorted(
            study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)),
            key=lambda t: t.number,
        ):
            speeds = tuple(float(v) for v in t.user_attrs.get("speeds_cm_s", []) if v is not None)
            seeds = tuple(int(s) for s in t.user_attrs.get("seeds", []))
            out.setdefault(
                point_key(t.params), Reevaluation(t.number, dict(t.params), speeds, seeds)
            )
    return out
