"""`allibot tune`: tune a terrain's gait with Bayesian optimisation into the trial database."""

from __future__ import annotations

from typing import Annotated

import typer

from allibot_cli.cli.db import DbOption, StorageOption
from allibot_cli.cli.hw_options import (
    BaudOption,
    CalibrationOption,
    CommandRateOption,
    OperatorOption,
    SerialOption,
    SourceOption,
)
from allibot_cli.cli.options import TerrainOption


def tune(
    terrain: TerrainOption = "flat-high-friction",
    backend: Annotated[str, typer.Option(help="The plant: sim, or an installed backend.")] = "sim",
    budget: Annotated[
        int | None,
        typer.Option(
            help="K_E: complete evaluations the study ends with (default: the terrain file's)."
        ),
    ] = None,
    seed_points: Annotated[
        int | None,
        typer.Option(
            help="K_S: random points before the model takes over (default: the terrain file's)."
        ),
    ] = None,
    repeats: Annotated[
        int | None,
        typer.Option(help="K: episodes per parameter point (default: the terrain file's)."),
    ] = None,
    sampler: Annotated[
        str | None,
        typer.Option(help="gp (GPSampler), tpe, random or cmaes (default: the terrain file's)."),
    ] = None,
    deterministic: Annotated[
        bool | None,
        typer.Option(
            "--deterministic/--noisy", help="K_D: tell the GP the objective has no noise."
        ),
    ] = None,
    db: DbOption = None,
    storage: StorageOption = None,
    study: Annotated[
        str | None, typer.Option(help="Study name (default <terrain>-<backend>).")
    ] = None,
    workers: Annotated[int, typer.Option(help="Worker processes, each with its own plant.")] = 1,
    seed: Annotated[
        int | None, typer.Option(help="Seed of the repeats and the sampler (default 0).")
    ] = None,
    enqueue: Annotated[
        list[str] | None,
        typer.Option(
            help="Evaluate this point first: A_K=20,A_B=15,T=4, or `baseline` (the terrain's). "
            "Repeat for several."
        ),
    ] = None,
    warm_start_from: Annotated[
        str | None, typer.Option(help="Evaluate the best points of this study first.")
    ] = None,
    top: Annotated[int, typer.Option(help="How many points --warm-start-from takes.")] = 3,
    serial: SerialOption = None,
    baud: BaudOption = None,
    source: SourceOption = None,
    operator: OperatorOption = None,
    calibration: CalibrationOption = None,
    command_rate_hz: CommandRateOption = None,
) -> None:
    """Tune the gait: each evaluation runs a parameter point K times; the mean speed is
    maximised. Running the same command again continues the study up to its budget."""
    from allibot_cli.cli.options import parse_assignments
    from allibot_cli.errors import AllibotError, Interrupted
    from allibot_cli.store import storage_url
    from allibot_cli.tuning import TuneOptions, TuneRequest, tune
    from allibot_cli.tuning.progress import TuneProgress
    from allibot_cli.tuning.summary import interruption_message, summary_lines

    points = tuple(
        (item, None if item.strip() == "baseline" else parse_assignments([item], "--enqueue"))
        for item in enqueue or []
    )
    from allibot_cli.cli.hw_options import hw_backend_options

    url = storage_url(db, storage)
    backend_options = hw_backend_options(
        backend,
        url,
        serial=serial,
        baud=baud,
        source=source,
        operator=operator,
        calibration=calibration,
        command_rate_hz=command_rate_hz,
    )
    request = TuneRequest(
        terrain=terrain,
        backend=backend,
        url=url,
        study_name=study,
        options=TuneOptions(budget, seed_points, repeats, sampler, deterministic, seed),
        workers=workers,
        enqueue=points,
        warm_start_from=warm_start_from,
        top=top,
        backend_options=backend_options,
    )
    progress = TuneProgress()
    try:
        result = tune(request, on_event=progress, on_start=progress.start)
    finally:
        progress.close()
    for note in result.notes:
        typer.echo(note, err=True)
    for line in summary_lines(result):
        typer.echo(line)
    if result.errors:
        raise AllibotError("; ".join(result.errors))
    if result.interrupted:
        raise Interrupted(interruption_message(result))
