"""`allibot replay`: simulate a stored run again (or draw a recorded one), plot or film it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from allibot_cli.cli.db import DbOption, StorageOption


def replay(
    run_id: Annotated[
        int | None, typer.Argument(help="The run's id (see `allibot runs`).", show_default=False)
    ] = None,
    study: Annotated[str | None, typer.Option(help="The run's study (with --trial).")] = None,
    trial: Annotated[int | None, typer.Option(help="The run's trial number.")] = None,
    repeat: Annotated[int, typer.Option(help="The run's repeat index within its trial.")] = 0,
    backend: Annotated[
        str | None,
        typer.Option(help="sim: also run a hardware run's parameters in simulation."),
    ] = None,
    terrain: Annotated[
        str | None,
        typer.Option(
            "--terrain",
            help="The terrain file to compare the stored terrain with "
            "[default: the built-in of that name, else NAME.yaml here].",
        ),
    ] = None,
    plot: Annotated[
        Path | None,
        typer.Option(help="Write the path, heading, error angle, γ_B and γ_L as a PNG."),
    ] = None,
    video: Annotated[
        Path | None,
        typer.Option(help="Film the run: FILE.mp4 or FILE.gif (overhead view, or floor plot)."),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    db: DbOption = None,
    storage: StorageOption = None,
) -> None:
    """Replay a stored run. A simulated run is simulated again from its stored seed, parameters
    and terrain text, and its deviation from the stored trajectory is reported (0 for the same
    allibot); a recorded run is drawn from its recording."""
    from allibot_cli.replay import ReplayRequest, replay
    from allibot_cli.store import storage_url

    request = ReplayRequest(
        url=storage_url(db, storage),
        run_id=run_id,
        study=study,
        trial=trial,
        repeat=repeat,
        backend=backend,
        terrain=terrain,
        plot=plot,
        video=video,
    )
    result = replay(request)
    if as_json:
        typer.echo(json.dumps(result.to_json()))
        return
    for line in result.lines():
        typer.echo(line)
