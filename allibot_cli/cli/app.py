"""The `allibot` command: wires the command modules together and turns user errors into
one-line messages with an exit code (no traceback)."""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from allibot_cli import __version__
from allibot_cli.cli import (
    bench,
    calibrate,
    db,
    emulate,
    gait,
    replay,
    report,
    run,
    runs,
    terrains,
    track,
    tune,
)
from allibot_cli.errors import AllibotError

app = typer.Typer(
    name="allibot",
    help="Tune the gait of the Alli-bot amphibious robot with Bayesian optimisation, "
    "in simulation and on the robot, and keep every trial.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode="markdown",
    add_completion=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"allibot {__version__}")
        raise typer.Exit()


@app.callback()
def root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Show the version."),
    ] = False,
) -> None:
    """allibot: gait tuning for an alligator-inspired amphibious robot."""


app.add_typer(terrains.app, name="terrains")
app.command("gait")(gait.gait)
app.command("tune")(tune.tune)
app.add_typer(db.app, name="db")
app.command("calibrate")(calibrate.calibrate)
app.command("track")(track.track)
app.command("bench")(bench.bench)
app.command("report")(report.report)
app.command("runs")(runs.runs)
app.command("replay")(replay.replay)
app.command("run")(run.run)
app.command("emulate")(emulate.emulate)
app.command("emulate-reset")(emulate.emulate_reset)


def main() -> None:
    try:
        app(standalone_mode=False)
    except AllibotError as exc:
        typer.echo(f"error: {exc}", err=True)
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        sys.exit(130)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except typer.Abort:
        typer.echo("aborted", err=True)
        sys.exit(130)
    except Exception as exc:
        # Click's usage errors (an unknown option, a missing argument). Typer bundles its own
        # click, so recognise them by their interface rather than by importing click.
        show, code = getattr(exc, "show", None), getattr(exc, "exit_code", None)
        if callable(show) and isinstance(code, int):
            show()
            sys.exit(code)
        raise


if __name__ == "__main__":
    main()
