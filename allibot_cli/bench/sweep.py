"""Run the bench's studies through :func:`allibot_cli.tuning.tune`, one study per process.

Each of ``workers`` spawned processes takes the next unfinished study from a queue and runs it
with ``tune`` (one tune worker, so one simulator per process): the same evaluations, repeats,
noise model, crash recovery and Ctrl-C handling as ``allibot tune``. A study that already holds
its budget is not started again; one cut short (Ctrl-C, a kill) continues through tune's own
resume, which fails the abandoned trial and evaluates its point again.

Ctrl-C (or SIGINT to the bench process) is passed on to every worker, again every couple of
seconds until they have stopped, so a worker that was between two steps stops too; a worker
whose parent has died interrupts itself the same way.
"""

from __future__ import annotations

import _thread
import contextlib
import multiprocessing
import os
import queue as queue_module
import signal
import threading
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from allibot_cli.bench.plan import BACKEND, BenchPlan, PlannedStudy

Emit = Callable[[dict[str, Any]], None]
RESEND_INTERRUPT_S = 2.0


@dataclass
class SweepReport:
    skipped: list[str] = field(default_factory=list)  # already at their budget
    finished: list[str] = field(default_factory=list)
    interrupted: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    @property
    def was_interrupted(self) -> bool:
        return bool(self.interrupted)


def tune_request(plan: BenchPlan, study: PlannedStudy, workers: int = 1) -> Any:
    from allibot_cli.tuning import TuneOptions, TuneRequest

    return TuneRequest(
        terrain=plan.request.terrain,
        backend=BACKEND,
        url=plan.request.url,
        study_name=study.name,
        options=TuneOptions(
            budget=study.budget,
            seed_points=study.seed_points,
            repeats=plan.repeats,
            sampler=study.sampler,
            deterministic=None,  # the terrain's K_D, as tune would
            seed=study.seed,
        ),
        workers=workers,
    )


def complete_counts(url: str, names: Sequence[str]) -> dict[str, int]:
    """Complete trials of each named study (0 for a study not yet created)."""
    import optuna
    from optuna.trial import TrialState

    from allibot_cli.store import open_store

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    with open_store(url) as store:
        storage = store.optuna_storage()
        existing = set(optuna.get_all_study_names(storage))
        out = {}
        for name in names:
            if name not in existing:
                out[name] = 0
                continue
            study = optuna.load_study(study_name=name, storage=storage)
            out[name] = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
        return out


def run_sweep(plan: BenchPlan, emit: Emit | None = None) -> SweepReport:
    """Run every planned study (sweep and reference) that is not yet at its budget."""
    emit = emit or (lambda event: None)
    # Seed by seed across the samplers, so that a bench stopped early has as many finished
    # studies for each sampler.
    studies = sorted(plan.studies, key=lambda s: (s.seed, plan.request.samplers.index(s.sampler)))
    if plan.reference is not None:
        studies.insert(0, plan.reference)  # the longest study first keeps the pool busy
    counts = complete_counts(plan.request.url, [s.name for s in studies])
    report = SweepReport()
    todo = []
    for s in studies:
        if counts[s.name] >= s.budget:
            report.skipped.append(s.name)
        else:
            todo.append(s)
    emit({"type": "plan", "total": len(studies), "skipped": len(report.skipped), "todo": len(todo)})
    if not todo:
        return report
    requests = [tune_request(plan, s) for s in todo]
    _run_pool(requests, min(plan.request.workers, len(requests)), emit, report)
    return report


def _run_pool(requests: list[Any], workers: int, emit: Emit, report: SweepReport) -> None:
    ctx = multiprocessing.get_context("spawn")
    tasks = ctx.Queue()
    events = ctx.Queue()
    for r in requests:
        tasks.put(r)
    for _ in range(workers):
        tasks.put(None)
    parent = os.getpid()
    processes = [
        ctx.Process(
            target=pool_process_main, args=(tasks, events, parent, i), name=f"allibot-bench-{i}"
        )
        for i in range(workers)
    ]
    interrupted_at: list[float] = []

    def forward_interrupt(signum: int, frame: Any) -> None:
        interrupted_at.append(time.monotonic())
        _signal_alive(processes)

    previous = signal.signal(signal.SIGINT, forward_interrupt)
    seen_done: set[int] = set()
    try:
        for p in processes:
            p.start()
        while any(p.is_alive() for p in processes):
            _drain(events, emit, report, seen_done, timeout=0.2)
            if interrupted_at and time.monotonic() - interrupted_at[-1] > RESEND_INTERRUPT_S:
                interrupted_at.append(time.monotonic())
                _signal_alive(processes)
        for p in processes:
            p.join()
        while _drain(events, emit, report, seen_done, timeout=0.3):
            pass
    finally:
        signal.signal(signal.SIGINT, previous)
        tasks.cancel_join_thread()  # studies left queued by an interrupt are not needed
    for i, p in enumerate(processes):
        if i not in seen_done and p.exitcode not in (0, 130):
            report.errors.append(f"bench worker {i}: exited with code {p.exitcode}")
    if interrupted_at and not report.interrupted:
        report.interrupted.append("(between studies)")


def _signal_alive(processes: list[Any]) -> None:
    for p in processes:
        if p.pid is not None and p.is_alive():
            with contextlib.suppress(ProcessLookupError):
                os.kill(p.pid, signal.SIGINT)


def _drain(events: Any, emit: Emit, report: SweepReport, seen_done: set[int], timeout: float):
    try:
        event = events.get(timeout=timeout)
    except queue_module.Empty:
        return False
    kind = event["type"]
    if kind == "study":
        if event["interrupted"]:
            report.interrupted.append(event["study"])
        elif event["complete"] >= event["budget"]:
            report.finished.append(event["study"])
        report.errors.extend(f"{event['study']}: {e}" for e in event["errors"])
    elif kind == "error":
        report.errors.append(f"{event['study']}: {event['message']}")
    elif kind == "exit":
        seen_done.add(event["worker"])
    emit(event)
    return True


class _ParentWatch(threading.Thread):
    """Interrupts this process (as Ctrl-C would) once its parent has gone."""

    def __init__(self, parent_pid: int):
        super().__init__(name="allibot-bench-parent-watch", daemon=True)
        self.parent_pid = parent_pid

    def run(self) -> None:
        while True:
            time.sleep(1.0)
            if os.getppid() != self.parent_pid:
                _thread.interrupt_main(signal.SIGINT)
                time.sleep(RESEND_INTERRUPT_S)


def pool_process_main(tasks: Any, events: Any, parent_pid: int, index: int) -> None:
    """A bench worker process: run studies from ``tasks`` until ``None`` or an interrupt."""
    from allibot_cli.errors import AllibotError
    from allibot_cli.tuning import tune

    stop = threading.Event()

    # Outside tune's own repeat loop a Ctrl-C only asks to stop, so no write is cut in half.
    signal.signal(signal.SIGINT, lambda signum, frame: stop.set())
    _ParentWatch(parent_pid).start()
    code = 0
    try:
        while not stop.is_set():
            try:
                # A timeout, so that a stop request is seen even if the queue never fills.
                request = tasks.get(timeout=1.0)
            except queue_module.Empty:
                continue
            if request is None:
                break
            started = time.monotonic()

            def on_event(event: dict[str, Any], study: str = request.study_name) -> None:
                if event.get("type") == "trial":
                    events.put({"type": "sweep_trial", "study": study, "mean": event["mean"]})

            try:
                result = tune(request, on_event=on_event)
            except AllibotError as exc:
                events.put({"type": "error", "study": request.study_name, "message": str(exc)})
                code = exc.exit_code
                break
            except Exception as exc:
                traceback.print_exc()
                message = f"{type(exc).__name__}: {exc}"
                events.put({"type": "error", "study": request.study_name, "message": message})
                code = 1
                break
            best = result.best.best_observed
            events.put(
                {
                    "type": "study",
                    "study": request.study_name,
                    "complete": result.complete,
                    "budget": result.settings.budget,
                    "trials_run": result.trials_run,
                    "best": best.mean_cm_s if best else None,
                    "seconds": time.monotonic() - started,
                    "interrupted": result.interrupted,
                    "errors": list(result.errors),
                    "worker": index,
                }
            )
            if result.interrupted:
                stop.set()
        if stop.is_set():
            code = 130
    finally:
        events.put({"type": "exit", "worker": index})
        events.close()
        events.join_thread()
    os._exit(code)
