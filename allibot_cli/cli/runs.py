"""`allibot runs`: list the stored runs with their ids, to find one to replay."""

from __future__ import annotations

from typing import Annotated

import typer

from allibot_cli.cli.db import DbOption, StorageOption


def runs(
    study: Annotated[str | None, typer.Option(help="Only the runs of this study.")] = None,
    db: DbOption = None,
    storage: StorageOption = None,
) -> None:
    """One line per stored run: id, study, trial, repeat, backend, outcome, speed, time."""
    from allibot_cli.replay.listing import list_runs, run_lines
    from allibot_cli.store import storage_url

    for line in run_lines(list_runs(storage_url(db, storage), study)):
        typer.echo(line)
