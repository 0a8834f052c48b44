"""One worker: its own plant, claiming and evaluating trials of a study until the budget is taken.

A trial is one parameter point evaluated with K repeats (:func:`~allibot_cli.core.objective.
evaluate_point`). Each repeat becomes a run row the moment it ends; the Optuna trial is told
its mean speed once all repeats are in. Repeats the point had completed in an earlier, crashed
or interrupted trial are reused (their rows move to the new trial), never run again.

Ctrl-C: during a repeat, the episode loop stops the plant and hands back the aborted repeat,
stored as ``aborted``; anywhere else (a database write, a proposal) the worker finishes that step
first. Either way the trial is failed with ``fail_reason = "interrupted"`` and its point is
queued again by the next run (see :mod:`.recovery`).
"""

from __future__ import annotations

import _thread
import math
import os
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from allibot_cli.errors import BackendError
from allibot_cli.tuning.claims import HEARTBEAT_ATTR, StudyLock, claim_trial
from allibot_cli.tuning.recovery import FAIL_REASON_ATTR, HEARTBEAT_S, POINT_ATTR, recover
from allibot_cli.tuning.samplers import limit_torch_threads, make_sampler, sampler_seed
from allibot_cli.tuning.settings import StudySettings

Emit = Callable[[dict[str, Any]], None]


@dataclass(frozen=True)
class WorkerSpec:
    """Everything a worker process needs (picklable, for ``multiprocessing`` spawn)."""

    url: str
    study_name: str
    terrain_text: str
    terrain_source: str
    settings: StudySettings
    worker_index: int = 0
    parent_pid: int | None = None  # a spawned worker stops when this process is gone
    backend_options: dict[str, Any] = field(default_factory=dict)  # create_plant(**...)


@dataclass
class WorkerReport:
    worker_index: int = 0
    trials_completed: list[int] = field(default_factory=list)
    repeats_run: int = 0
    repeats_reused: int = 0
    interrupted: bool = False
    interrupted_trial: int | None = None
    aborted_repeat: int | None = None  # repeat index recorded as aborted, if one was cut short


class TrialInterrupted(Exception):
    """Ctrl-C arrived between repeats; the last repeat is stored, the trial is cut short."""


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
MAX_UNMEASURED_IN_A_ROW = 3


class InterruptGuard:
    """Ctrl-C and SIGTERM: interrupt a running repeat at once, anything else at the next check.

    Raising KeyboardInterrupt in the middle of a database write could leave a row written and
    not accounted for; so outside a repeat Ctrl-C only sets :attr:`requested`.
    """

    def __init__(self) -> None:
        self.requested = False
        self.in_repeat = False
        self._previous: Any = None

    def _handle(self, signum: int, frame: Any) -> None:
        self.requested = True
        if self.in_repeat:
            self.in_repeat = False  # a second Ctrl-C must not interrupt the clean-up
            raise KeyboardInterrupt

    def install(self) -> None:
        # SIGTERM (a plain `kill`, a batch scheduler) must stop the robot as Ctrl-C does.
        if threading.current_thread() is threading.main_thread():
            self._previous = {sig: signal.signal(sig, self._handle) for sig in STOP_SIGNALS}

    def uninstall(self) -> None:
        for sig, previous in (self._previous or {}).items():
            signal.signal(sig, previous)
        self._previous = None


class Heartbeat(threading.Thread):
    """Refreshes the running trial's heartbeat; stops a spawned worker whose parent died."""

    def __init__(self, storage: Any, parent_pid: int | None):
        super().__init__(name="allibot-heartbeat", daemon=True)
        self.storage = storage
        self.parent_pid = parent_pid
        self.trial_id: int | None = None
        self._stopped = threading.Event()
        self._last = 0.0
        self._orphaned = False

    def run(self) -> None:
        while not self._stopped.wait(1.0):
            if (
                self.parent_pid is not None
                and not self._orphaned
                and os.getppid() != self.parent_pid
            ):
                self._orphaned = True
                _thread.interrupt_main(signal.SIGINT)
            trial_id = self.trial_id
            if trial_id is not None and time.time() - self._last >= HEARTBEAT_S:
                try:
                    self.storage.set_trial_system_attr(trial_id, HEARTBEAT_ATTR, time.time())
                    self._last = time.time()
                except Exception:  # the trial finished meanwhile, or the database is busy
                    pass

    def stop(self) -> None:
        self._stopped.set()


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None


class Worker:
    def __init__(self, spec: WorkerSpec, emit: Emit | None = None):
        import optuna

        from allibot_cli.backends import load_backend
        from allibot_cli.config.loading import parse_terrain
        from allibot_cli.store import open_store

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        self.spec = spec
        self.settings = spec.settings
        self.emit = emit or (lambda event: None)
        self.terrain = parse_terrain(spec.terrain_text, spec.terrain_source)
        self.store = open_store(spec.url, upgrade=False)
        self.storage = self.store.optuna_storage()
        self.study = optuna.load_study(study_name=spec.study_name, storage=self.storage)
        self.lock = StudyLock(self.store, spec.study_name)
        self.distributions = distributions_of_settings(self.settings)
        self.guard = InterruptGuard()
        self.unmeasured_in_a_row = 0
        self.report = WorkerReport(worker_index=spec.worker_index)
        if self.settings.sampler == "gp":
            limit_torch_threads()
        self.plant = load_backend(self.settings.backend).create_plant(
            self.terrain, **spec.backend_options
        )

    def run(self) -> WorkerReport:
        heartbeat = Heartbeat(self.storage, self.spec.parent_pid)
        self.guard.install()
        self.emit({"type": "ready", "worker": self.spec.worker_index})
        heartbeat.start()
        try:
            while not self.guard.requested:
                trial = claim_trial(
                    self.study,
                    self.storage,
                    self.lock,
                    self.settings.budget,
                    self.distributions,
                    lambda number: make_sampler(
                        self.settings, sampler_seed(self.settings.seed, number)
                    ),
                )
                if trial is None:
                    # The budget is taken; if part of it is held by trials another worker
                    # abandoned (it crashed), take their points over instead of leaving them.
                    if recover(self.study, self.storage, self.lock, self.settings.budget).retried:
                        continue
                    break
                heartbeat.trial_id = trial._trial_id
                try:
                    self._evaluate(trial)
                except Exception:
                    # This process lives on (a library caller may run more studies): free the
                    # trial now rather than leave it RUNNING under a live pid.
                    self._fail_quietly(trial, "crashed")
                    raise
                finally:
                    heartbeat.trial_id = None
            if self.guard.requested:
                self.report.interrupted = True
        finally:
            heartbeat.stop()
            self.guard.uninstall()
            self.close()
        return self.report

    def close(self) -> None:
        self.plant.close()
        self.store.close()

    def _evaluate(self, trial: Any) -> None:
        from allibot_cli.core.episode import RepeatInterrupted
        from allibot_cli.core.objective import evaluate_point, repeat_seed
        from allibot_cli.store import measured_repeats, record_from_result, result_from_record

        s, name = self.settings, self.spec.study_name
        number = trial.number
        point_number = trial.user_attrs.get(POINT_ATTR)
        if point_number is None:
            point_number = number
            trial.set_user_attr(POINT_ATTR, number)
        point = {**s.fixed_params, **trial.params}
        seeds = [repeat_seed(s.seed, point_number, k) for k in range(s.repeats)]
        if self.guard.requested:
            self._fail_interrupted(trial)
            return

        with self.store.session() as session:
            reused = {
                k: r
                for k, r in measured_repeats(session, name, point_number).items()
                if k < s.repeats and r.seed == seeds[k]
            }
            for record in reused.values():
                record.trial_number = number
        done = {k: result_from_record(r) for k, r in reused.items()}
        run_ids = {k: r.id for k, r in reused.items()}
        self.report.repeats_reused += len(reused)
        for k in sorted(reused):
            self.emit(self._repeat_event(number, k, done[k], reused=True))

        def store_repeat(k: int, result: Any, trial_number: int = number) -> int:
            self.guard.in_repeat = False
            record = record_from_result(
                result,
                repeat_index=k,
                backend=s.backend,
                terrain_name=s.terrain_name,
                terrain_text=self.spec.terrain_text,
                params=point,
                study_name=name,
                trial_number=trial_number,
                point_number=point_number,
                calibration_id=(result.recording or {}).get("calibration_id"),
            )
            with self.store.session() as session:
                session.add(record)
                session.flush()
                run_id = record.id
            return run_id

        def on_repeat(k: int, result: Any) -> None:
            run_ids[k] = store_repeat(k, result)
            self.report.repeats_run += 1
            self.emit(self._repeat_event(number, k, result, reused=False))
            if self.guard.requested:
                raise TrialInterrupted
            self.guard.in_repeat = True

        self.guard.in_repeat = True
        try:
            evaluation = evaluate_point(
                self.plant, self.terrain, point, seeds, done=done, on_repeat=on_repeat
            )
        except RepeatInterrupted as exc:
            self.guard.in_repeat = False
            k = min(set(range(s.repeats)) - set(run_ids))
            store_repeat(k, exc.result)
            self.report.aborted_repeat = k
            self._fail_interrupted(trial)
            return
        except (TrialInterrupted, KeyboardInterrupt):
            self.guard.in_repeat = False
            self._fail_interrupted(trial)
            return
        finally:
            self.guard.in_repeat = False

        speeds = evaluation.speeds_cm_s
        mean, sd = evaluation.mean_speed_cm_s, evaluation.sd_speed_cm_s
        trial.set_user_attr("speeds_cm_s", [_finite_or_none(v) for v in speeds])
        trial.set_user_attr("mean_speed_cm_s", _finite_or_none(mean))
        trial.set_user_attr("sd_speed_cm_s", _finite_or_none(sd))
        trial.set_user_attr("outcomes", [r.outcome for r in evaluation.repeats])
        trial.set_user_attr("run_ids", [run_ids[k] for k in range(s.repeats)])
        trial.set_user_attr("seeds", seeds)
        trial.set_user_attr("reused_repeats", sorted(reused))
        if math.isfinite(mean):
            self.study.tell(trial, mean)
            self.report.trials_completed.append(number)
            self.emit(
                {
                    "type": "trial",
                    "trial": number,
                    "params": dict(trial.params),
                    "mean": mean,
                    "sd": sd,
                    "worker": self.spec.worker_index,
                }
            )
        else:
            # No repeat measured anything (every one an error): not a value for the model.
            from optuna.trial import TrialState

            trial.set_user_attr(FAIL_REASON_ATTR, "no_measurement")
            self.study.tell(trial, state=TrialState.FAIL)
            self.emit(
                {
                    "type": "failed",
                    "trial": number,
                    "outcomes": [r.outcome for r in evaluation.repeats],
                }
            )
            self.unmeasured_in_a_row += 1
            if self.unmeasured_in_a_row >= MAX_UNMEASURED_IN_A_ROW:
                # A plant that fails every repeat would otherwise burn through trials forever.
                last = evaluation.repeats[-1]
                raise BackendError(
                    f"{self.unmeasured_in_a_row} evaluations in a row measured nothing (every "
                    f"repeat {last.outcome}); last: {last.message or 'no message'}"
                )
            return
        self.unmeasured_in_a_row = 0

    def _fail_quietly(self, trial: Any, reason: str) -> None:
        from optuna.trial import TrialState

        try:
            trial.set_user_attr(FAIL_REASON_ATTR, reason)
            self.study.tell(trial, state=TrialState.FAIL)
        except Exception:  # the database itself may be what failed; recovery will see it
            pass

    def _fail_interrupted(self, trial: Any) -> None:
        from optuna.trial import TrialState

        trial.set_user_attr(FAIL_REASON_ATTR, "interrupted")
        self.study.tell(trial, state=TrialState.FAIL)
        self.report.interrupted = True
        self.report.interrupted_trial = trial.number
        self.guard.requested = True
        self.emit(
            {
                "type": "interrupted",
                "trial": trial.number,
                "aborted_repeat": self.report.aborted_repeat,
            }
        )

    def _repeat_event(self, trial: int, k: int, result: Any, *, reused: bool) -> dict[str, Any]:
        return {
            "type": "repeat",
            "trial": trial,
            "repeat": k,
            "outcome": result.outcome,
            "speed": _finite_or_none(result.speed_cm_s),
            "reused": reused,
            "worker": self.spec.worker_index,
        }


def distributions_of_settings(settings: StudySettings) -> dict[str, Any]:
    from optuna.distributions import FloatDistribution

    return {k: FloatDistribution(lo, hi) for k, (lo, hi) in sorted(settings.search_space.items())}


def run_worker(spec: WorkerSpec, emit: Emit | None = None) -> WorkerReport:
    return Worker(spec, emit).run()
