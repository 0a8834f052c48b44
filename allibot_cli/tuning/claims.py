"""Claiming trials so that every worker, on every machine, together meet the budget exactly.

Optuna numbers trials atomically but knows nothing of a budget shared by several processes:
two workers that both see 14 of 15 trials taken would both ask for the 15th. So counting the
trials and asking for one happen under :class:`StudyLock`:

- PostgreSQL: a transaction-scoped advisory lock (``pg_advisory_xact_lock``), which any number
  of machines share and which the server releases if the holder dies;
- SQLite (one machine): an exclusive ``flock`` on the database's directory. ``flock`` locks are
  separate from the POSIX locks SQLite takes on the file itself, need no extra file, and are
  released by the kernel when the holder dies.

Every claim records who runs the trial (host, pid, heartbeat) while still holding the lock, so
a RUNNING trial without that record was abandoned mid-claim (see :mod:`.recovery`).
"""

from __future__ import annotations

import hashlib
import os
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from allibot_cli.errors import StorageError
from allibot_cli.store import Store, display_url

HOST_ATTR = "allibot:host"
PID_ATTR = "allibot:pid"
HEARTBEAT_ATTR = "allibot:heartbeat"


class StudyLock:
    """A lock shared by every allibot process working on ``study_name`` in ``store``."""

    def __init__(self, store: Store, study_name: str):
        self.store = store
        digest = hashlib.sha256(f"allibot-study:{study_name}".encode()).digest()
        self.key = int.from_bytes(digest[:8], "big", signed=True)

    @contextmanager
    def hold(self) -> Iterator[None]:
        dialect = self.store.engine.dialect.name
        if dialect == "postgresql":
            from sqlalchemy import text

            with self.store.engine.begin() as conn:
                conn.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": self.key})
                yield
            return
        if dialect == "sqlite" and self.store.sqlite_path is not None:
            import fcntl

            directory = self.store.sqlite_path.resolve().parent
            fd = os.open(directory, os.O_RDONLY)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX)
                yield
            finally:
                os.close(fd)  # closing releases the flock
            return
        raise StorageError(
            f"{display_url(self.store.url)}: allibot tune needs SQLite or PostgreSQL storage "
            f"(claiming trials among workers), not {dialect}"
        )


def mark_claimed(storage: Any, trial_id: int) -> None:
    storage.set_trial_system_attr(trial_id, HOST_ATTR, socket.gethostname())
    storage.set_trial_system_attr(trial_id, PID_ATTR, os.getpid())
    storage.set_trial_system_attr(trial_id, HEARTBEAT_ATTR, time.time())


def active_trials(study: Any) -> list[Any]:
    """Trials that hold a place in the budget: complete, running or waiting to run."""
    from optuna.trial import TrialState

    states = (TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING)
    return study.get_trials(deepcopy=False, states=states)


def claim_trial(
    study: Any,
    storage: Any,
    lock: StudyLock,
    budget: int,
    distributions: dict[str, Any],
    make_sampler: Any,
) -> Any | None:
    """The next trial to evaluate, or None when the budget is taken.

    A waiting trial (an enqueued point or a retry) already holds its place and is taken first;
    otherwise a new trial is asked for while fewer than ``budget`` are complete or under way.
    ``make_sampler(trial_number)`` builds the sampler that proposes it.
    """
    from optuna.trial import TrialState

    with lock.hold():
        trials = study.get_trials(deepcopy=False)
        taken = sum(
            t.state in (TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING) for t in trials
        )
        has_waiting = any(t.state == TrialState.WAITING for t in trials)
        if not has_waiting and taken >= budget:
            return None
        study.sampler = make_sampler(len(trials))
        trial = study.ask(fixed_distributions=distributions)
        mark_claimed(storage, trial._trial_id)
        return trial
