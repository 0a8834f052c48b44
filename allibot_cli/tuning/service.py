"""``allibot tune`` as a library call: :func:`tune` creates or continues a study and runs its
workers until the study holds its budget of complete trials.

Everything that can be refused is checked before anything is written: the terrain, the backend,
the sampler, the budget against the seed points, the points to enqueue, the database (see
:func:`~allibot_cli.store.open_store`), and, for an existing study, that this run's settings
agree with the ones stored with it.
"""

from __future__ import annotations

import math
import multiprocessing
import queue as queue_module
import signal
import sys
import traceback
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from typing import Any

from allibot_cli.errors import AllibotError, UsageError
from allibot_cli.tuning.best import BestPoints, best_points, point_results
from allibot_cli.tuning.claims import StudyLock
from allibot_cli.tuning.recovery import RecoveryReport, recover
from allibot_cli.tuning.settings import (
    StudySettings,
    TuneOptions,
    check_counts,
    check_sampler,
    new_settings,
    resumed_settings,
)
from allibot_cli.tuning.worker import STOP_SIGNALS, WorkerReport, WorkerSpec, run_worker

Emit = Callable[[dict[str, Any]], None]


@dataclass(frozen=True)
class TuneRequest:
    terrain: str  # a built-in name or a YAML path
    backend: str
    url: str  # from allibot_cli.store.storage_url
    study_name: str | None = None  # default "<terrain>-<backend>"
    options: TuneOptions = field(default_factory=TuneOptions)
    workers: int = 1
    enqueue: tuple[tuple[str, dict[str, float] | None], ...] = ()  # (as given, values | baseline)
    warm_start_from: str | None = None
    top: int = 3
    backend_options: dict[str, Any] = field(default_factory=dict)  # to create_plant


@dataclass
class TuneResult:
    study_name: str
    url: str
    settings: StudySettings
    created: bool
    recovery: RecoveryReport
    best: BestPoints
    complete: int  # complete trials in the study now
    measured_repeats: int  # episodes behind them
    reports: list[WorkerReport] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    @property
    def interrupted(self) -> bool:
        return any(r.interrupted for r in self.reports)

    @property
    def trials_run(self) -> int:
        return sum(len(r.trials_completed) for r in self.reports)

    @property
    def repeats_run(self) -> int:
        return sum(r.repeats_run for r in self.reports)

    @property
    def repeats_reused(self) -> int:
        return sum(r.repeats_reused for r in self.reports)


def tune(
    request: TuneRequest,
    on_event: Emit | None = None,
    on_start: Callable[[int, int, int, float], None] | None = None,
) -> TuneResult:
    """Create or continue the study and run it to its budget.

    ``on_event`` receives the workers' progress events; ``on_start(budget, complete, repeats,
    best)`` is called once before the first trial.
    """
    from allibot_cli.backends import load_backend
    from allibot_cli.config.loading import load_terrain, terrain_text
    from allibot_cli.store import open_store, terrain_sha256
    from allibot_cli.tuning.warm_start import enqueue_points, warm_start_points

    emit = on_event or (lambda event: None)
    terrain = load_terrain(request.terrain)
    text = terrain_text(request.terrain)
    load_backend(request.backend)
    opts = request.options
    if opts.sampler is not None:
        check_sampler(opts.sampler)
    if request.workers < 1:
        raise UsageError(f"--workers {request.workers}: must be at least 1")
    wanted = new_settings(terrain, terrain_sha256(text), request.backend, opts)
    points = enqueue_points(list(request.enqueue), terrain, wanted.search_space)
    study_name = request.study_name or f"{terrain.name}-{request.backend}"

    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    with open_store(request.url) as store:
        storage = store.optuna_storage()
        if request.warm_start_from is not None:
            # A resumed study has the same space (else it is refused below); read before writing.
            points += warm_start_points(
                storage, request.warm_start_from, request.top, wanted.search_space
            )
        lock = StudyLock(store, study_name)
        with lock.hold():
            study, settings, created, notes = _create_or_continue(storage, study_name, wanted, opts)
        recovery = recover(study, storage, lock, settings.budget, points)

        complete_before = _complete(study)
        if on_start is not None:
            observed = best_points(point_results(study)).best_observed
            on_start(
                settings.budget,
                len(complete_before),
                settings.repeats,
                observed.mean_cm_s if observed else math.nan,
            )
        to_claim = max(0, settings.budget - len(complete_before))
        reports: list[WorkerReport] = []
        errors: list[str] = []
        if to_claim > 0:
            specs = [
                WorkerSpec(
                    store.url,
                    study_name,
                    text,
                    request.terrain,
                    settings,
                    i,
                    backend_options=dict(request.backend_options),
                )
                for i in range(min(request.workers, to_claim))
            ]
            reports, errors = _run_workers(specs, emit)

        complete = _complete(study)
        from allibot_cli.store import count_measured_runs

        with store.session() as session:
            measured = count_measured_runs(session, study_name, [t.number for t in complete])
        return TuneResult(
            study_name=study_name,
            url=store.url,
            settings=settings,
            created=created,
            recovery=recovery,
            best=best_points(point_results(study)),
            complete=len(complete),
            measured_repeats=measured,
            reports=reports,
            notes=notes,
            errors=errors,
        )


def _complete(study: Any) -> list[Any]:
    from optuna.trial import TrialState

    return study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))


def _create_or_continue(
    storage: Any, study_name: str, wanted: StudySettings, opts: TuneOptions
) -> tuple[Any, StudySettings, bool, list[str]]:
    import optuna

    notes: list[str] = []
    if study_name in optuna.get_all_study_names(storage):
        study = optuna.load_study(study_name=study_name, storage=storage)
        try:
            stored = StudySettings.from_user_attrs(study.user_attrs)
        except (KeyError, TypeError, ValueError, IndexError):
            raise UsageError(
                f"study {study_name!r} exists in this database but was not created by "
                "allibot tune; give --study NEW_NAME"
            ) from None
        settings = resumed_settings(study_name, stored, wanted, opts)
        if settings.budget > stored.budget:
            study.set_user_attr("budget", settings.budget)
        if stored.terrain_sha256 != wanted.terrain_sha256:
            notes.append(
                f"note: terrain {wanted.terrain_name!r} has changed since the study was created "
                "(same search space); the runs keep the terrain text they were made with"
            )
        return study, settings, False, notes
    check_counts(wanted)
    study = optuna.create_study(study_name=study_name, storage=storage, direction="maximize")
    from allibot_cli import __version__

    for key, value in {**wanted.to_user_attrs(), "allibot_version": __version__}.items():
        study.set_user_attr(key, value)
    return study, wanted, True, notes


def _run_workers(specs: list[WorkerSpec], emit: Emit) -> tuple[list[WorkerReport], list[str]]:
    if len(specs) == 1:
        return [run_worker(specs[0], emit)], []
    return WorkerPool(specs, emit).run()


class WorkerPool:
    """Spawned worker processes on one study, and their progress events.

    Ctrl-C in a terminal reaches every process; a signal sent to this process alone (``kill
    -INT``, ``kill``) is passed on, so that each worker stops its plant and stores its repeat.
    The workers start with the stop signals ignored (inherited) and say ``ready`` once their
    own handler is installed: a stop that comes earlier is passed on then, so it is never lost
    and never kills a worker half-way through its start.
    """

    def __init__(self, specs: list[WorkerSpec], emit: Emit):
        import os

        self.emit = emit
        self.ctx = multiprocessing.get_context("spawn")
        self.events = self.ctx.Queue()
        specs = [replace(s, parent_pid=os.getpid()) for s in specs]
        self.processes = [
            self.ctx.Process(
                target=worker_process_main, args=(s, self.events), name=f"allibot-worker-{i}"
            )
            for i, s in enumerate(specs)
        ]
        self.ready: set[int] = set()
        self.stopping: list[int] = []
        self.reports: dict[int, WorkerReport] = {}
        self.errors: list[str] = []

    def _signal(self, i: int, signum: int) -> None:
        import os

        p = self.processes[i]
        if p.pid is not None and p.is_alive():
            os.kill(p.pid, signum)

    def _forward(self, signum: int, frame: Any) -> None:
        self.stopping.append(signum)
        for i in self.ready:
            self._signal(i, signum)

    def run(self) -> tuple[list[WorkerReport], list[str]]:
        previous = {sig: signal.signal(sig, signal.SIG_IGN) for sig in STOP_SIGNALS}
        try:
            for p in self.processes:
                p.start()
            for sig in STOP_SIGNALS:
                signal.signal(sig, self._forward)
            while any(p.is_alive() for p in self.processes):
                self._drain(timeout=0.2)
            for p in self.processes:
                p.join()
            while self._drain(timeout=0.5):
                pass
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
        for i, p in enumerate(self.processes):
            if i in self.reports or any(e.startswith(f"worker {i}:") for e in self.errors):
                continue
            if self.stopping:  # stopped while it was still starting: nothing of it to keep
                self.reports[i] = WorkerReport(worker_index=i, interrupted=True)
            else:
                self.errors.append(f"worker {i}: exited with code {p.exitcode} before reporting")
        return [self.reports[i] for i in sorted(self.reports)], self.errors

    def _drain(self, timeout: float) -> bool:
        try:
            event = self.events.get(timeout=timeout)
        except queue_module.Empty:
            return False
        kind = event["type"]
        if kind == "ready":
            self.ready.add(event["worker"])
            if self.stopping:
                self._signal(event["worker"], self.stopping[0])
        elif kind == "done":
            report = WorkerReport(**event["report"])
            self.reports[report.worker_index] = report
        elif kind == "error":
            self.errors.append(f"worker {event['worker']}: {event['message']}")
        else:
            self.emit(event)
        return True


def worker_process_main(spec: WorkerSpec, events: Any) -> None:
    """Entry point of a spawned worker process."""
    code = 0
    try:
        report = run_worker(spec, events.put)
        events.put({"type": "done", "report": asdict(report)})
        code = 130 if report.interrupted else 0
    except AllibotError as exc:
        events.put({"type": "error", "worker": spec.worker_index, "message": str(exc)})
        code = exc.exit_code
    except KeyboardInterrupt:  # before the worker's own handler was installed: nothing started
        report = WorkerReport(worker_index=spec.worker_index, interrupted=True)
        events.put({"type": "done", "report": asdict(report)})
        code = 130
    except Exception as exc:
        traceback.print_exc()
        message = f"{type(exc).__name__}: {exc}"
        events.put({"type": "error", "worker": spec.worker_index, "message": message})
        code = 1
    events.close()
    events.join_thread()
    sys.exit(code)
