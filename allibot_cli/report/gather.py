"""Gather the paper's results table straight from the trial database, one row per study.

A row is built from Optuna's trials (their parameters and the ``speeds_cm_s`` user attribute the
tune worker stores) and from allibot's runs (the trajectories and the terrain text each run was
made with). Nothing is recomputed from a simulator: the report shows what the database holds.

Baseline: the terrain's hand-tuned parameters when a complete trial evaluated them (queued with
``--enqueue baseline``, or the same values given explicitly), as mean ± sd over that trial's
repeats; otherwise the mean ± sd over the random seed points of their mean speeds. A seed point
is a trial the sampler proposed while fewer than K_S trials were complete (what Optuna's
``n_startup_trials`` counts), i.e. a random point.

Tuned: the noise-robust best of :func:`allibot_cli.tuning.best.best_points`, as mean ± sd over
its repeats. The factor of improvement is tuned mean / baseline mean, undefined when the
baseline speed is not positive.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from allibot_cli.errors import StorageError, UsageError

# What a complete trial was, for the table and the history figure.
ORIGIN_SEED = "seed"  # random seed point of the sampler
ORIGIN_MODEL = "model"  # proposed by the sampler's model (GP, TPE, ...)
ORIGIN_BASELINE = "baseline"  # the terrain's hand-tuned point
ORIGIN_ENQUEUED = "enqueued"  # --enqueue with given values
ORIGIN_WARM_START = "warm start"  # --warm-start-from another study


@dataclass(frozen=True)
class Speed:
    mean_cm_s: float
    sd_cm_s: float
    n: int  # repeats (or points, for a seed-point baseline) behind the mean

    def describe(self) -> str:
        return f"{self.mean_cm_s:.2f} ± {self.sd_cm_s:.2f}"


def speed_of(values: Sequence[float]) -> Speed:
    finite = [float(v) for v in values if v is not None and math.isfinite(v)]
    n = len(finite)
    if n == 0:
        return Speed(math.nan, math.nan, 0)
    mean = sum(finite) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in finite) / (n - 1)) if n > 1 else 0.0
    return Speed(mean, sd, n)


@dataclass(frozen=True)
class Evaluation:
    """One complete trial: a parameter point and its measured repeats."""

    index: int  # position among the study's complete trials, from 0
    trial_number: int
    params: dict[str, float]  # tuned parameters, config units
    speeds_cm_s: tuple[float, ...]
    origin: str  # one of the ORIGIN_* values

    @property
    def speed(self) -> Speed:
        return speed_of(self.speeds_cm_s)


@dataclass(frozen=True)
class StoredPath:
    """One stored run's floor path, for the trajectory figures."""

    run_id: int
    trial_number: int
    repeat_index: int
    outcome: str
    speed_cm_s: float | None
    trajectory: dict[str, list[float]]


@dataclass
class StudyReport:
    study: str
    terrain_name: str
    slope_deg: float
    swimming: bool
    backend: str
    evaluations: int  # complete trials
    budget: int
    repeats: int
    seed_points: int
    sampler: str
    baseline: Speed | None
    baseline_source: str  # "hand-tuned" or "random seed points"; "" when there is none
    baseline_trials: tuple[int, ...]
    tuned: Speed
    tuned_trial: int
    tuned_params: dict[str, float]
    fixed_params: dict[str, float]
    search_space: dict[str, tuple[float, float]]
    units: dict[str, str]
    factor: float | None
    terrain: Any  # TerrainConfig parsed from the terrain text the runs stored
    history: list[Evaluation] = field(default_factory=list)
    paths: dict[int, list[StoredPath]] = field(default_factory=dict)  # best and baseline trials
    notes: list[str] = field(default_factory=list)

    @property
    def tuned_gait(self) -> dict[str, float]:
        """Every gait symbol of the tuned point (fixed ones included), config units."""
        return {**self.fixed_params, **self.tuned_params}

    def to_json(self) -> dict[str, Any]:
        def speed(s: Speed | None) -> dict[str, Any] | None:
            if s is None:
                return None
            return {"mean_cm_s": s.mean_cm_s, "sd_cm_s": s.sd_cm_s, "n": s.n}

        return {
            "study": self.study,
            "terrain": self.terrain_name,
            "slope_deg": self.slope_deg,
            "swimming": self.swimming,
            "backend": self.backend,
            "evaluations": self.evaluations,
            "budget": self.budget,
            "repeats": self.repeats,
            "seed_points": self.seed_points,
            "sampler": self.sampler,
            "baseline": speed(self.baseline),
            "baseline_source": self.baseline_source,
            "baseline_trials": list(self.baseline_trials),
            "tuned": speed(self.tuned),
            "tuned_trial": self.tuned_trial,
            "tuned_params": self.tuned_params,
            "fixed_params": self.fixed_params,
            "factor": self.factor,
            "notes": self.notes,
        }


@dataclass
class Report:
    where: str  # the database, without password
    studies: list[StudyReport]
    skipped: list[str] = field(default_factory=list)  # one line per study left out, and why


def _same_point(a: dict[str, float], b: dict[str, float]) -> bool:
    return a.keys() == b.keys() and all(abs(a[k] - b[k]) <= 1e-9 * max(1.0, abs(a[k])) for k in a)


def _origins(trials: Sequence[Any], seed_points: int) -> dict[int, str]:
    """Each trial's origin, by trial number; a retry takes the origin of the trial it retries."""
    from optuna.trial import TrialState

    by_number = {t.number: t for t in trials}
    complete_numbers = sorted(t.number for t in trials if t.state == TrialState.COMPLETE)

    def origin(t: Any, depth: int = 0) -> str:
        given = str(t.user_attrs.get("origin", ""))
        if given.startswith("retry of trial ") and depth < len(trials):
            original = by_number.get(int(given.removeprefix("retry of trial ").split()[0]))
            if original is not None:
                return origin(original, depth + 1)
        if given == "baseline":
            return ORIGIN_BASELINE
        if given == "enqueue":
            return ORIGIN_ENQUEUED
        if given.startswith("warm start"):
            return ORIGIN_WARM_START
        complete_before = sum(n < t.number for n in complete_numbers)
        return ORIGIN_SEED if complete_before < seed_points else ORIGIN_MODEL

    return {t.number: origin(t) for t in trials}


def _terrain_of_runs(runs: Sequence[Any]) -> tuple[Any, list[str]]:
    from allibot_cli.config.loading import parse_terrain

    notes = []
    if len({r.terrain_sha256 for r in runs}) > 1:
        notes.append("the terrain file changed during the study; slope shown from the newest run")
    newest = runs[-1]
    return parse_terrain(newest.terrain_text, f"terrain text stored with run {newest.id}"), notes


def study_report(study: Any, runs: Sequence[Any]) -> StudyReport:
    """The row and the figure data of one allibot study; ``runs`` are its RunRecords."""
    from optuna.trial import TrialState

    from allibot_cli.core.params import PARAMS
    from allibot_cli.tuning.best import best_points, point_results
    from allibot_cli.tuning.settings import StudySettings

    name = study.study_name
    settings = StudySettings.from_user_attrs(study.user_attrs)
    trials = study.get_trials(deepcopy=False)
    complete = sorted((t for t in trials if t.state == TrialState.COMPLETE), key=lambda t: t.number)
    if not complete:
        raise UsageError(
            f"study {name!r} has no complete evaluation yet; run `allibot tune` to continue it"
        )
    if not runs:
        raise UsageError(f"study {name!r} has complete trials but no stored runs")
    terrain, notes = _terrain_of_runs(runs)
    origins = _origins(trials, settings.seed_points)
    points = {p.trial_number: p for p in point_results(study)}
    history = [
        Evaluation(i, t.number, dict(t.params), points[t.number].speeds_cm_s, origins[t.number])
        for i, t in enumerate(complete)
    ]

    best = best_points(list(points.values())).robust_best
    if best is None:
        raise UsageError(f"study {name!r} has no complete evaluation with a measured repeat")

    baseline_point = None
    if terrain.baseline is not None:
        full = terrain.gait_point(terrain.baseline)
        baseline_point = {k: v for k, v in full.items() if k in settings.search_space}
    hand = [
        e
        for e in history
        if e.origin == ORIGIN_BASELINE
        or (baseline_point is not None and _same_point(e.params, baseline_point))
    ]
    if hand:
        baseline = speed_of([s for e in hand for s in e.speeds_cm_s])
        source, baseline_trials = "hand-tuned", tuple(e.trial_number for e in hand)
    else:
        seeds = [e for e in history if e.origin == ORIGIN_SEED and e.speed.n > 0]
        if seeds:
            baseline = speed_of([e.speed.mean_cm_s for e in seeds])
            source, baseline_trials = "random seed points", tuple(e.trial_number for e in seeds)
        else:
            baseline, source, baseline_trials = None, "", ()
            notes.append("no baseline: neither the hand-tuned point nor a seed point is complete")
    factor = None
    if baseline is not None and baseline.mean_cm_s > 0:
        factor = best.mean_cm_s / baseline.mean_cm_s

    wanted = {best.trial_number, *baseline_trials}
    paths: dict[int, list[StoredPath]] = {}
    for r in runs:
        if r.trial_number in wanted and r.is_measurement:
            paths.setdefault(r.trial_number, []).append(
                StoredPath(
                    r.id, r.trial_number, r.repeat_index, r.outcome, r.speed_cm_s, r.trajectory
                )
            )

    return StudyReport(
        study=name,
        terrain_name=settings.terrain_name,
        slope_deg=float(terrain.surface.slope_deg),
        swimming=terrain.is_swimming,
        backend=settings.backend,
        evaluations=len(complete),
        budget=settings.budget,
        repeats=settings.repeats,
        seed_points=settings.seed_points,
        sampler=settings.sampler,
        baseline=baseline,
        baseline_source=source,
        baseline_trials=baseline_trials,
        tuned=speed_of(best.speeds_cm_s),
        tuned_trial=best.trial_number,
        tuned_params=dict(sorted(best.params.items())),
        fixed_params=dict(sorted(settings.fixed_params.items())),
        search_space=dict(sorted(settings.search_space.items())),
        units={s: PARAMS[s].unit for s in PARAMS},
        factor=factor,
        terrain=terrain,
        history=history,
        paths=paths,
        notes=notes,
    )


def _is_allibot_study(summary: Any) -> bool:
    return "search_space" in summary.user_attrs and "terrain_name" in summary.user_attrs


def gather_report(url: str, studies: Sequence[str] = ()) -> Report:
    """Every allibot study in the database at ``url`` (or the ``studies`` named), as rows.

    Raises :class:`UsageError` (one line) for a database without studies, an unknown study, a
    named study with no complete trial, and when no study has a complete trial; a study not
    named that has no complete trial yet is left out and listed in ``Report.skipped``.
    """
    import optuna
    from sqlalchemy import inspect

    from allibot_cli.store import display_url, open_store
    from allibot_cli.store.database import engine_kwargs

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    where = display_url(url)
    _check_exists(url)
    with open_store(url, upgrade=False) as store:
        tables = set(inspect(store.engine).get_table_names())
        if "studies" not in tables:
            raise UsageError(f"{where}: no studies in this database; run `allibot tune` first")
        if "allibot_runs" not in tables:
            raise StorageError(f"{where}: no allibot tables; run `allibot db upgrade` first")
        from allibot_cli.store import schema

        with store.engine.connect() as connection:
            if not schema.schema_status(connection).is_current:
                raise StorageError(
                    f"{where}: allibot's tables are behind this allibot; run `allibot db upgrade`"
                )
        storage = optuna.storages.RDBStorage(
            url,
            engine_kwargs=engine_kwargs(url),
            skip_compatibility_check=True,
            skip_table_creation=True,
        )
        try:
            summaries = {s.study_name: s for s in optuna.get_all_study_summaries(storage)}
            ours = sorted(n for n, s in summaries.items() if _is_allibot_study(s))
            if not ours:
                raise UsageError(
                    f"{where}: no allibot studies in this database; run `allibot tune` first"
                )
            for name in studies:
                if name not in summaries:
                    raise UsageError(
                        f"--study {name!r}: no such study in {where}; studies: {', '.join(ours)}"
                    )
                if name not in ours:
                    raise UsageError(
                        f"--study {name!r} was not made by `allibot tune`; allibot studies: "
                        + ", ".join(ours)
                    )
            chosen = list(dict.fromkeys(studies)) or ours
            report = Report(where, [])
            with store.session() as session:
                for name in chosen:
                    study = optuna.load_study(study_name=name, storage=storage)
                    runs = _runs_light(session, name)
                    try:
                        report.studies.append(study_report(study, runs))
                    except UsageError as exc:
                        if studies:
                            raise
                        report.skipped.append(str(exc))
        finally:
            storage.engine.dispose()
    if not report.studies:
        raise UsageError(
            f"{where}: no study has a complete evaluation yet ({', '.join(ours)}); "
            "run `allibot tune` to continue one"
        )
    return report


def _runs_light(session: Any, study: str) -> Sequence[Any]:
    """A study's runs with the bulky columns loaded only when read (the trajectories of the
    best and baseline trials, the newest run's terrain text)."""
    from sqlalchemy import select
    from sqlalchemy.orm import defer

    from allibot_cli.store import RunRecord

    stmt = (
        select(RunRecord)
        .where(RunRecord.study_name == study)
        .options(
            defer(RunRecord.trajectory), defer(RunRecord.recording), defer(RunRecord.terrain_text)
        )
        .order_by(RunRecord.id)
    )
    return session.scalars(stmt).all()


def _check_exists(url: str) -> None:
    from pathlib import Path

    from sqlalchemy.engine import make_url

    parsed = make_url(url)
    if parsed.get_backend_name() == "sqlite" and not Path(parsed.database or "").is_file():
        raise StorageError(f"--db {parsed.database}: no such database file")
