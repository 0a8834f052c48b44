"""``allibot bench`` as a library call: sweep, re-evaluate, score, write.

1. :func:`~.sweep.run_sweep`: every (sampler, K_S) x seed study to the largest budget, and the
   optional dense reference search, through ``tune`` over ``workers`` processes;
2. :func:`~.reevaluation.reevaluate`: each study's chosen point at each budget, and the best
   trial means, measured again with fresh seeds (``tune`` with the points enqueued);
3. :func:`~.analysis.analyse`: fractions of the reference, quartiles, evaluations to 90 %, the
   recommendation; then the table, ``bench.json``, the figures and ``--apply``.

Every step reads what it needs back from the storage, so a bench stopped anywhere continues
where it was when run again, and a finished bench run again only recomputes its figures.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from allibot_cli.bench.plan import BenchPlan, BenchRequest, make_plan
from allibot_cli.bench.sweep import SweepReport
from allibot_cli.errors import AllibotError, Interrupted

Emit = Callable[[dict[str, Any]], None]


@dataclass
class BenchOutcome:
    plan: BenchPlan
    sweep: SweepReport
    result: dict[str, Any]
    written: list[Path] = field(default_factory=list)


def bench(request: BenchRequest, emit: Emit | None = None) -> BenchOutcome:
    import optuna

    from allibot_cli.bench.analysis import analyse, points_to_reevaluate
    from allibot_cli.bench.apply import check_apply_path, write_recommendation
    from allibot_cli.bench.reevaluation import load_reevaluations, reevaluate
    from allibot_cli.bench.sweep import run_sweep
    from allibot_cli.bench.traces import load_traces
    from allibot_cli.store import open_store

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    emit = emit or (lambda event: None)
    plan = make_plan(request)
    if request.apply is not None:
        check_apply_path(request.apply, request.terrain)
    if request.out is not None and request.out.exists() and not request.out.is_dir():
        from allibot_cli.errors import UsageError

        raise UsageError(f"--out {request.out}: exists and is not a directory")
    open_store(request.url).close()  # refuse a bad database before any process starts

    sweep = run_sweep(plan, emit)
    if sweep.errors:
        raise AllibotError("; ".join(sweep.errors))
    if sweep.was_interrupted:
        raise Interrupted(
            f"interrupted: {len(sweep.finished)} studies finished in this run, "
            f"{len(sweep.interrupted)} cut short; run the same command again to continue"
        )

    traces = load_traces(plan)
    points = points_to_reevaluate(plan, traces)
    result = reevaluate(plan, points, emit)
    if result.errors:
        raise AllibotError("; ".join(result.errors))
    if result.interrupted:
        raise Interrupted(
            f"interrupted while re-evaluating: {result.complete}/{result.settings.budget} "
            "points measured; run the same command again to continue"
        )
    reevals = load_reevaluations(request.url, plan.reevaluation_study)
    outcome = BenchOutcome(plan, sweep, analyse(plan, traces, reevals))

    if request.out is not None:
        from allibot_cli.bench.figures import plot_boxes, plot_convergence
        from allibot_cli.bench.report import write_json

        request.out.mkdir(parents=True, exist_ok=True)
        outcome.written += [
            write_json(outcome.result, request.out / "bench.json"),
            plot_convergence(outcome.result, request.out / "convergence.png"),
            plot_boxes(outcome.result, request.out / "boxplot.png"),
        ]
    if request.apply is not None:
        rec = outcome.result["recommendation"]
        outcome.written.append(
            write_recommendation(request.terrain, request.apply, rec["budget"], rec["seed_points"])
        )
    return outcome
