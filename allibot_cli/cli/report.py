"""`allibot report`: the paper's results table from the trial database; with --out, the
documents and figures."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from allibot_cli.cli.db import DbOption, StorageOption


def report(
    db: DbOption = None,
    storage: StorageOption = None,
    study: Annotated[
        list[str] | None,
        typer.Option("--study", help="Only this study; repeat for several [default: all]."),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(
            help="Write report.md, a self-contained report.html and the PNG figures here."
        ),
    ] = None,
) -> None:
    """One row per study: terrain, backend, evaluations, baseline and tuned speed, tuned
    parameters and the factor of improvement."""
    from allibot_cli.report import gather_report, text_table, write_report
    from allibot_cli.store import storage_url

    result = gather_report(storage_url(db, storage), study or ())
    for line in text_table(result.studies):
        typer.echo(line)
    for line in result.skipped:
        typer.echo(f"left out: {line}", err=True)
    if out is not None:
        written = write_report(result, out)
        typer.echo(
            f"wrote {written.markdown.name}, {written.html.name}, {written.json.name} and "
            f"{len(written.figures)} figures to {out}"
        )
