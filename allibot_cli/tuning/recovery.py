"""Resume after a crash or Ctrl-C: fail abandoned trials and queue their points again.

Optuna's heartbeats only work inside ``study.optimize``, not with ask-and-tell, and GPSampler
treats RUNNING trials as pending points, so a trial left RUNNING by a killed process must be
failed before the study goes on. A RUNNING trial is abandoned when:

- it has no claim record (its claimer died while claiming it), or
- it was claimed on this host by a process that no longer exists, or
- its heartbeat (refreshed every :data:`HEARTBEAT_S` seconds by the worker) is older than
  :data:`STALE_AFTER_S` seconds, for a trial claimed on another machine.

Each abandoned or interrupted trial's point is enqueued again with the same ``point_number``,
so it gets the same repeat seeds, and the repeats it had completed are reused. Everything here
runs under the study lock, so two machines resuming together queue a point once.
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from allibot_cli.tuning.claims import HEARTBEAT_ATTR, HOST_ATTR, PID_ATTR, StudyLock

HEARTBEAT_S = 10.0
STALE_AFTER_S = 120.0

POINT_ATTR = "point_number"
FAIL_REASON_ATTR = "fail_reason"
ORIGIN_ATTR = "origin"
# Failures whose point deserves another evaluation; "no_measurement" (every repeat an error)
# does not: the point was evaluated and could not be measured.
RETRIED_FAILURES = ("crashed", "interrupted")


@dataclass
class RecoveryReport:
    failed_stale: list[int] = field(default_factory=list)  # trial numbers failed now
    retried: list[int] = field(default_factory=list)  # trial numbers whose point was queued
    enqueued: int = 0  # warm-start / --enqueue points queued
    skipped_enqueue: int = 0  # points not queued: already in the study or no room left


def point_number_of(trial: Any) -> int:
    return int(trial.user_attrs.get(POINT_ATTR, trial.number))


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def is_abandoned(trial: Any, now: float | None = None) -> bool:
    attrs = trial.system_attrs
    if HOST_ATTR not in attrs or PID_ATTR not in attrs:
        return True
    if attrs[HOST_ATTR] == socket.gethostname():
        return attrs[PID_ATTR] != os.getpid() and not _pid_alive(int(attrs[PID_ATTR]))
    now = time.time() if now is None else now
    return now - float(attrs.get(HEARTBEAT_ATTR, 0.0)) > STALE_AFTER_S


def recover(
    study: Any,
    storage: Any,
    lock: StudyLock,
    budget: int,
    points_to_enqueue: Sequence[tuple[Mapping[str, float], str]] = (),
) -> RecoveryReport:
    """Fail abandoned trials, queue their points again, then queue ``points_to_enqueue``.

    ``points_to_enqueue`` are ``(params, origin)`` pairs (``--enqueue``, ``--warm-start-from``);
    a point already in the study is not queued twice, and nothing is queued beyond the budget.
    """
    from optuna.trial import TrialState

    report = RecoveryReport()
    with lock.hold():
        for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
            if is_abandoned(trial):
                storage.set_trial_user_attr(trial._trial_id, FAIL_REASON_ATTR, "crashed")
                storage.set_trial_state_values(trial._trial_id, TrialState.FAIL)
                report.failed_stale.append(trial.number)

        trials = study.get_trials(deepcopy=False)
        taken_states = (TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING)
        taken = [t for t in trials if t.state in taken_states]
        room = budget - len(taken)
        pending_points = {point_number_of(t) for t in taken}
        seen = [dict(t.params) for t in taken]
        for trial in trials:
            if room <= 0:
                break
            if trial.state != TrialState.FAIL:
                continue
            if trial.user_attrs.get(FAIL_REASON_ATTR) not in RETRIED_FAILURES:
                continue
            point = point_number_of(trial)
            if point in pending_points or not trial.params:
                continue
            study.enqueue_trial(
                dict(trial.params),
                user_attrs={POINT_ATTR: point, ORIGIN_ATTR: f"retry of trial {trial.number}"},
            )
            pending_points.add(point)
            seen.append(dict(trial.params))
            report.retried.append(trial.number)
            room -= 1

        for params, origin in points_to_enqueue:
            if room <= 0 or any(_same_point(params, p) for p in seen):
                report.skipped_enqueue += 1
                continue
            study.enqueue_trial(dict(params), user_attrs={ORIGIN_ATTR: origin})
            seen.append(dict(params))
            report.enqueued += 1
            room -= 1
    return report


def _same_point(a: Mapping[str, float], b: Mapping[str, float]) -> bool:
    return a.keys() == b.keys() and all(abs(a[k] - b[k]) <= 1e-9 * max(1.0, abs(a[k])) for k in a)
