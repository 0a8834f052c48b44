"""Open an existing trial database for reading, find stored runs, and list them (`allibot runs`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

from allibot_cli.errors import StorageError, UsageError


def open_existing(url: str):
    """The store at ``url``, which must exist and be at this allibot's schema; nothing written."""
    from sqlalchemy import inspect
    from sqlalchemy.engine import make_url

    from allibot_cli.store import display_url, open_store, schema

    parsed = make_url(url)
    if parsed.get_backend_name() == "sqlite" and not Path(parsed.database or "").is_file():
        raise StorageError(f"--db {parsed.database}: no such database file")
    store = open_store(url, upgrade=False)
    try:
        if "allibot_runs" not in inspect(store.engine).get_table_names():
            raise UsageError(
                f"{display_url(url)}: no stored runs in this database; run `allibot tune` first"
            )
        with store.engine.connect() as connection:
            if not schema.schema_status(connection).is_current:
                raise StorageError(
                    f"{display_url(url)}: allibot's tables are behind this allibot; "
                    "run `allibot db upgrade`"
                )
    except BaseException:
        store.close()
        raise
    return store


@dataclass(frozen=True)
class RunLine:
    id: int
    kind: str
    study: str | None
    trial: int | None
    repeat: int
    backend: str
    terrain: str
    outcome: str
    speed_cm_s: float | None
    travel_time_s: float
    started_at: datetime


def list_runs(url: str, study: str | None = None) -> list[RunLine]:
    """Every stored run (or a study's), oldest first."""
    from sqlalchemy import select

    from allibot_cli.store import RunRecord, display_url, study_names_with_runs

    with open_existing(url) as store, store.session() as session:
        stmt = select(
            RunRecord.id,
            RunRecord.kind,
            RunRecord.study_name,
            RunRecord.trial_number,
            RunRecord.repeat_index,
            RunRecord.backend,
            RunRecord.terrain_name,
            RunRecord.outcome,
            RunRecord.speed_cm_s,
            RunRecord.travel_time_s,
            RunRecord.started_at,
        ).order_by(RunRecord.id)
        if study is not None:
            stmt = stmt.where(RunRecord.study_name == study)
        rows = [RunLine(*row) for row in session.execute(stmt)]
        if not rows:
            if study is None:
                raise UsageError(
                    f"{display_url(url)}: no stored runs in this database; run `allibot tune` first"
                )
            names = study_names_with_runs(session)
            raise UsageError(
                f"--study {study!r}: no runs of such a study in {display_url(url)}; "
                f"studies with runs: {', '.join(names) or 'none'}"
            )
    return rows


def run_lines(rows: Sequence[RunLine]) -> list[str]:
    header = ("id", "study", "trial", "repeat", "backend", "terrain", "outcome", "speed", "time")
    cells = [list(header)]
    for r in rows:
        speed = (
            "-"
            if r.speed_cm_s is None or not math.isfinite(r.speed_cm_s)
            else (f"{r.speed_cm_s:.2f} cm/s")
        )
        cells.append(
            [
                str(r.id),
                r.study or f"({r.kind})",
                "-" if r.trial is None else str(r.trial),
                str(r.repeat),
                r.backend,
                r.terrain,
                r.outcome,
                speed,
                f"{r.travel_time_s:.2f} s",
            ]
        )
    widths = [max(len(c[i]) for c in cells) for i in range(len(header))]
    right = {0, 2, 3, 7, 8}
    return [
        "  ".join(
            c[i].rjust(widths[i]) if i in right else c[i].ljust(widths[i])
            for i in range(len(header))
        ).rstrip()
        for c in cells
    ]


def find_run(
    session: Any,
    run_id: int | None = None,
    study: str | None = None,
    trial: int | None = None,
    repeat: int = 0,
):
    """The RunRecord named by its id, or by study, trial and repeat; one-line errors."""
    from sqlalchemy import func, select

    from allibot_cli.store import RunRecord, runs_of_trial, study_names_with_runs

    if run_id is not None:
        if study is not None or trial is not None:
            raise UsageError("give either RUN_ID or --study NAME --trial N, not both")
        record = session.get(RunRecord, run_id)
        if record is None:
            low, high = session.execute(
                select(func.min(RunRecord.id), func.max(RunRecord.id))
            ).one()
            known = "none stored" if low is None else f"stored ids run from {low} to {high}"
            raise UsageError(f"run {run_id}: no such run; {known} (see `allibot runs`)")
        return record
    if study is None or trial is None:
        raise UsageError("give a RUN_ID, or --study NAME and --trial N (see `allibot runs`)")
    names = study_names_with_runs(session)
    if study not in names:
        raise UsageError(
            f"--study {study!r}: no runs of such a study; studies with runs: "
            f"{', '.join(names) or 'none'}"
        )
    runs = runs_of_trial(session, study, trial)
    if not runs:
        trials = session.scalars(
            select(RunRecord.trial_number)
            .where(RunRecord.study_name == study, RunRecord.trial_number.is_not(None))
            .distinct()
            .order_by(RunRecord.trial_number)
        ).all()
        shown = ", ".join(map(str, trials))
        raise UsageError(f"--trial {trial}: study {study!r} has no runs of it; trials: {shown}")
    for record in runs:
        if record.repeat_index == repeat:
            return record
    repeats = ", ".join(str(r.repeat_index) for r in runs)
    raise UsageError(f"--repeat {repeat}: trial {trial} of {study!r} has repeats {repeats}")
