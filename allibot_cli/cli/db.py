"""`allibot db`: check or upgrade the schemas of the trial database (allibot's and Optuna's)."""

from __future__ import annotations

from typing import Annotated

import typer

app = typer.Typer(help="Check or upgrade the trial database (allibot's tables and Optuna's).")

DbOption = Annotated[
    str | None, typer.Option("--db", help="The SQLite trial database (default allibot.db).")
]
StorageOption = Annotated[
    str | None,
    typer.Option(
        "--storage", help="A database URL instead of --db, e.g. postgresql+psycopg://u@host/db."
    ),
]


def _print(status) -> None:
    a = status.allibot
    state = "current" if a.is_current else f"behind, the code is at {a.head}"
    typer.echo(f"{status.where}: allibot schema {a.current or 'absent'} ({state})")
    o_state = (
        "current"
        if status.optuna_current == status.optuna_head
        else f"behind, Optuna is at {status.optuna_head}"
    )
    typer.echo(f"{status.where}: optuna schema {status.optuna_current or 'absent'} ({o_state})")


@app.command("check")
def check(db: DbOption = None, storage: StorageOption = None) -> None:
    """Report allibot's schema revision against the code's, and whether Optuna's is current.

    Exits 1 when either needs `allibot db upgrade`; writes nothing.
    """
    from allibot_cli.store import storage_url
    from allibot_cli.store.checks import check_database

    status = check_database(storage_url(db, storage))
    _print(status)
    if not status.is_current:
        typer.echo("run `allibot db upgrade` to bring it up to date", err=True)
        raise SystemExit(1)


@app.command("upgrade")
def upgrade(db: DbOption = None, storage: StorageOption = None) -> None:
    """Create or upgrade allibot's tables and Optuna's in the database."""
    from allibot_cli.store import storage_url
    from allibot_cli.store.checks import upgrade_database

    _print(upgrade_database(storage_url(db, storage)))
