"""Points evaluated before the sampler's own: ``--enqueue`` and ``--warm-start-from``.

``--enqueue A_K=20,A_B=15,T=4`` (or ``--enqueue baseline``, the terrain's hand-tuned point)
queues a given point; ``--warm-start-from STUDY --top N`` queues the N best points of another
study in the same database (e.g. the simulator's study of a terrain, to seed tuning it on the
robot), ranked by the robust criterion of :mod:`.best`. Values are in degrees and seconds and
must lie within this study's search space.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from allibot_cli.errors import UsageError
from allibot_cli.tuning.best import best_points, point_results

Point = tuple[dict[str, float], str]  # (tuned params, origin)


def check_point(
    values: Mapping[str, float], space: Mapping[str, tuple[float, float]], what: str
) -> dict[str, float]:
    tuned = ", ".join(sorted(space))
    for k in values:
        if k not in space:
            raise UsageError(
                f"{what}: {k} is not a tuned parameter of this study; allowed: {tuned}"
            )
    missing = sorted(set(space) - set(values))
    if missing:
        raise UsageError(
            f"{what}: missing {', '.join(missing)}; give every tuned parameter: {tuned}"
        )
    for k, v in values.items():
        lo, hi = space[k]
        if not lo <= v <= hi:
            raise UsageError(
                f"{what}: {k}={v:g} is outside the search space; allowed: [{lo:g}, {hi:g}]"
            )
    return {k: float(values[k]) for k in sorted(space)}


def enqueue_points(
    items: list[tuple[str, dict[str, float] | None]],
    terrain: Any,
    space: Mapping[str, tuple[float, float]],
) -> list[Point]:
    """``items`` are ``(text as given, parsed values)``; values None means the baseline."""
    points = []
    for text, values in items:
        if values is None:
            if terrain.baseline is None:
                raise UsageError(f"--enqueue baseline: terrain {terrain.name!r} has no baseline")
            full = terrain.gait_point(terrain.baseline)
            values = {k: v for k, v in full.items() if k in space}
            points.append((check_point(values, space, "--enqueue baseline"), "baseline"))
            continue
        points.append((check_point(values, space, f"--enqueue {text}"), "enqueue"))
    return points


def warm_start_points(
    storage: Any, source: str, top: int, space: Mapping[str, tuple[float, float]]
) -> list[Point]:
    import optuna

    if top < 1:
        raise UsageError(f"--top {top}: must be at least 1")
    names = optuna.get_all_study_names(storage)
    if source not in names:
        raise UsageError(
            f"--warm-start-from {source!r}: no such study in this database; studies: "
            f"{', '.join(sorted(names)) or 'none'}"
        )
    study = optuna.load_study(study_name=source, storage=storage)
    ranked = sorted(best_points(point_results(study)).points, key=lambda p: -p.lcb_cm_s)
    points = []
    for p in ranked[:top]:
        values = {k: v for k, v in p.params.items() if k in space}
        what = f"--warm-start-from {source} (trial {p.trial_number})"
        points.append(
            (check_point(values, space, what), f"warm start from {source} trial {p.trial_number}")
        )
    return points
