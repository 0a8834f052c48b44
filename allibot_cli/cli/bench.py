"""`allibot bench`: choose the optimiser's settings (K_E, K_S) in simulation; compare samplers."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from allibot_cli.cli.db import StorageOption
from allibot_cli.cli.options import TerrainOption


class BenchProgress:
    """One line on standard error per finished study and per re-evaluated point."""

    def __init__(self, workers: int = 1) -> None:
        self.workers = workers
        self.todo = self.done = 0
        self.seconds: list[float] = []
        self.reeval_total = self.reeval_done = 0

    def __call__(self, event: dict[str, Any]) -> None:
        kind = event.get("type")
        if kind == "plan":
            self.todo = event["todo"]
            if event["skipped"]:
                typer.echo(
                    f"{event['skipped']} of {event['total']} studies already finished; "
                    "not run again",
                    err=True,
                )
        elif kind == "study":
            self.done += 1
            best = "-" if event["best"] is None else f"{event['best']:.2f} cm/s"
            state = " (interrupted)" if event["interrupted"] else ""
            eta_text = ""
            if not event["interrupted"]:
                self.seconds.append(event["seconds"])
                left = self.todo - self.done
                # Studies of one bench cost about the same; the re-evaluations come on top.
                eta = sum(self.seconds) / len(self.seconds) * left / min(self.workers, max(left, 1))
                eta_text = f"; about {eta / 60:.0f} min of studies left" if left else ""
            typer.echo(
                f"[{self.done}/{self.todo}] {event['study']}: {event['complete']}/"
                f"{event['budget']} evaluations, best {best}, {event['seconds']:.0f} s"
                f"{state}{eta_text}",
                err=True,
            )
        elif kind == "reevaluate":
            self.reeval_total = event["new"]
            if event["new"]:
                typer.echo(
                    f"re-evaluating {event['new']} chosen points with fresh seeds "
                    f"({event['total'] - event['new']} measured before)",
                    err=True,
                )
        elif kind == "trial":  # a re-evaluation, from tune's worker
            self.reeval_done += 1
            typer.echo(
                f"  re-evaluated {self.reeval_done}/{self.reeval_total}: "
                f"{event['mean']:.2f} ± {event['sd']:.2f} cm/s",
                err=True,
            )


def bench(
    terrain: TerrainOption = "flat-high-friction",
    budgets: Annotated[
        str, typer.Option(help="K_E values to compare; each study runs to the largest.")
    ] = "10,15,20,30,40,50",
    seed_points: Annotated[
        str, typer.Option(help="K_S values to compare (random points before the model).")
    ] = "3,4,5",
    samplers: Annotated[str, typer.Option(help="Samplers: gp, tpe, random, cmaes.")] = (
        "gp,tpe,random"
    ),
    seeds: Annotated[int, typer.Option(help="Independent studies per sampler and K_S.")] = 10,
    repeats: Annotated[
        int | None, typer.Option(help="K: episodes per evaluation (default: the terrain's).")
    ] = None,
    workers: Annotated[int, typer.Option(help="Processes, each running one study.")] = 1,
    db: Annotated[
        str | None,
        typer.Option(
            "--db", help="SQLite file of the bench's studies (default: allibot-bench.db)."
        ),
    ] = None,
    storage: StorageOption = None,
    reference_trials: Annotated[
        int, typer.Option(help="Evaluations of a dense random search for the reference (0: none).")
    ] = 0,
    reevaluate_repeats: Annotated[
        int, typer.Option(help="Episodes re-measuring each chosen point, with fresh seeds.")
    ] = 5,
    out: Annotated[
        Path | None,
        typer.Option(help="Write bench.json, convergence.png and boxplot.png here."),
    ] = None,
    apply: Annotated[
        Path | None,
        typer.Option(help="Write a copy of the terrain file with the recommended K_E and K_S."),
    ] = None,
) -> None:
    """Choose K_E and K_S as the paper did: many short studies per sampler in simulation, each
    scored by a fresh re-evaluation of its chosen point against the best speed known. Running
    the same command again continues an interrupted bench."""
    from allibot_cli.bench.plan import (
        DEFAULT_BENCH_DB,
        BenchRequest,
        parse_int_list,
        parse_samplers,
    )
    from allibot_cli.bench.report import table_lines
    from allibot_cli.bench.service import bench as run_bench
    from allibot_cli.store import storage_url

    request = BenchRequest(
        terrain=terrain,
        url=storage_url(db if db is not None or storage is not None else DEFAULT_BENCH_DB, storage),
        budgets=parse_int_list(budgets, "--budgets"),
        seed_points=parse_int_list(seed_points, "--seed-points"),
        samplers=parse_samplers(samplers),
        seeds=seeds,
        repeats=repeats,
        workers=workers,
        reference_trials=reference_trials,
        reevaluate_repeats=reevaluate_repeats,
        out=out,
        apply=apply,
    )
    outcome = run_bench(request, emit=BenchProgress(workers))
    for note in outcome.plan.notes:
        typer.echo(note, err=True)
    for line in table_lines(outcome.result):
        typer.echo(line)
    for path in outcome.written:
        typer.echo(f"wrote {path}")
