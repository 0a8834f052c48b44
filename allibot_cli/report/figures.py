"""The report's figures: per study (history, speed against parameters, trajectories, gait) and
per terrain (simulation against hardware, when both were tuned)."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from allibot_cli.report.gather import ORIGIN_SEED, StoredPath, StudyReport
from allibot_cli.report.table import format_params


@dataclass(frozen=True)
class Figure:
    path: Path
    caption: str
    study: str | None  # None: a figure across studies


def file_stem(name: str) -> str:
    """A study or terrain name made safe as a file name."""
    return re.sub(r"[^A-Za-z0-9_.+-]+", "_", name).strip("._") or "study"


def history_figure(row: StudyReport, out: Path) -> Figure:
    from allibot_cli.figures.history import EvaluationPoint, plot_history

    points = [
        EvaluationPoint(
            number=e.index,
            params=e.params,
            repeat_speeds_cm_s=e.speeds_cm_s,
            is_seed_point=e.origin == ORIGIN_SEED,
            origin=e.origin,
            trial_number=e.trial_number,
        )
        for e in row.history
    ]
    best = next(e.index for e in row.history if e.trial_number == row.tuned_trial)
    path = plot_history(
        points, row.study, out / f"{file_stem(row.study)}-history.png", highlight=best
    )
    return Figure(
        path,
        f"{row.study}: mean speed of each evaluation (error bars: its repeats, min to max), "
        "the random seed points, the best mean so far and the robust best (ringed).",
        row.study,
    )


def parameters_figure(row: StudyReport, out: Path) -> Figure:
    from allibot_cli.figures.history import EvaluationPoint, plot_speed_vs_params

    points = [
        EvaluationPoint(e.index, e.params, e.speeds_cm_s, e.origin == ORIGIN_SEED)
        for e in row.history
    ]
    best = next(e.index for e in row.history if e.trial_number == row.tuned_trial)
    path = plot_speed_vs_params(
        points,
        list(row.search_space),
        row.units,
        row.study,
        out / f"{file_stem(row.study)}-parameters.png",
        highlight=best,
    )
    return Figure(
        path,
        f"{row.study}: mean speed of each evaluation against each tuned parameter "
        "(colour: evaluation order; ring: the robust best).",
        row.study,
    )


def _floor_path(p: StoredPath, label: str, colour: str, linestyle: str):
    from allibot_cli.figures.trajectory import FloorPath

    tr = p.trajectory

    def arr(key: str) -> np.ndarray:
        return np.array([np.nan if v is None else v for v in tr[key]], dtype=float)

    return FloorPath(
        label, arr("t_s"), arr("x_m"), arr("y_m"), arr("heading_rad"), colour, linestyle
    )


def _speed_label(p: StoredPath) -> str:
    speed = "-" if p.speed_cm_s is None else f"{p.speed_cm_s:.2f} cm/s"
    return f"repeat {p.repeat_index}: {p.outcome}, {speed}"


def trajectory_figure(row: StudyReport, out: Path) -> Figure:
    from allibot_cli.figures.trajectory import plot_paths

    paths = []
    blues = ("tab:blue", "navy", "tab:cyan", "tab:purple")
    for k, p in enumerate(row.paths.get(row.tuned_trial, [])):
        label = f"best, trial {row.tuned_trial} {_speed_label(p)}"
        paths.append(_floor_path(p, label, blues[k % len(blues)], "-"))
    baseline_trials = _baseline_trials_to_draw(row)
    oranges = ("tab:orange", "tab:red", "tab:brown", "goldenrod")
    k = 0
    for trial in baseline_trials:
        for p in row.paths.get(trial, []):
            label = f"baseline, trial {trial} {_speed_label(p)}"
            paths.append(_floor_path(p, label, oranges[k % len(oranges)], "--"))
            k += 1
    course = row.terrain.course
    path = plot_paths(
        paths,
        course.start_xy_m,
        course.goal_xy_m,
        course.acceptance_radius_m,
        row.study,
        out / f"{file_stem(row.study)}-trajectories.png",
    )
    which = (
        "the hand-tuned baseline"
        if row.baseline_source == "hand-tuned"
        else "the seed point closest to the baseline mean"
    )
    return Figure(
        path,
        f"{row.study}: floor paths of every repeat of the robust best (solid) and of {which} "
        "(dashed); arrows show the heading every 2 s.",
        row.study,
    )


def _baseline_trials_to_draw(row: StudyReport) -> list[int]:
    """The hand-tuned trial, or the one seed point whose mean is closest to the baseline's."""
    if row.baseline is None or row.tuned_trial in row.baseline_trials:
        return [t for t in row.baseline_trials if t != row.tuned_trial][:1]
    if row.baseline_source == "hand-tuned":
        return list(row.baseline_trials[:1])
    means = {e.trial_number: e.speed.mean_cm_s for e in row.history}
    target = row.baseline.mean_cm_s
    return [min(row.baseline_trials, key=lambda t: abs(means[t] - target))]


def gait_figure(row: StudyReport, out: Path) -> Figure:
    from allibot_cli.core.gait import joint_angles
    from allibot_cli.core.params import GaitParams
    from allibot_cli.figures.gait import plot_joint_angles

    gait = row.tuned_gait
    params = GaitParams.from_symbols(gait)
    t = np.linspace(0.0, 2.0 * params.period_s, 400)
    angles = np.degrees(joint_angles(t, params))
    shown = format_params(gait, row.units)
    path = plot_joint_angles(
        t,
        angles,
        f"{row.study}: joint angles of the tuned gait over two periods\n{shown}",
        out / f"{file_stem(row.study)}-gait.png",
    )
    return Figure(
        path,
        f"{row.study}: servo angles of the tuned gait (trial {row.tuned_trial}) over two "
        "periods, without steering offsets.",
        row.study,
    )


def comparison_figures(rows: Sequence[StudyReport], out: Path) -> list[Figure]:
    """One figure per terrain tuned both in simulation and on another backend."""
    from allibot_cli.figures.comparison import TunedResult, plot_sim_vs_hw

    figures = []
    by_terrain: dict[str, list[StudyReport]] = {}
    for r in rows:
        by_terrain.setdefault(r.terrain_name, []).append(r)
    for terrain, group in sorted(by_terrain.items()):
        backends = {r.backend for r in group}
        if "sim" not in backends or len(backends) < 2:
            continue
        group = sorted(group, key=lambda r: (r.backend != "sim", r.backend, r.study))
        results = [
            TunedResult(r.study, r.backend, r.tuned.mean_cm_s, r.tuned.sd_cm_s, r.tuned_params)
            for r in group
        ]
        path = plot_sim_vs_hw(
            terrain, results, group[0].units, out / f"{file_stem(terrain)}-sim-vs-hw.png"
        )
        figures.append(
            Figure(
                path,
                f"{terrain}: tuned speed (mean ± sd over its repeats) and tuned parameters in "
                "simulation and on the robot (" + ", ".join(r.study for r in group) + ").",
                None,
            )
        )
    return figures


def study_figures(row: StudyReport, out: Path) -> list[Figure]:
    return [
        history_figure(row, out),
        parameters_figure(row, out),
        trajectory_figure(row, out),
        gait_figure(row, out),
    ]
