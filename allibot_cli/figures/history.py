"""Optimisation history (the paper's figure 11) and speed against each tuned parameter."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from allibot_cli.figures._style import pyplot


@dataclass(frozen=True)
class EvaluationPoint:
    """One completed evaluation as the figures need it."""

    number: int  # evaluation index in the study, from 0
    params: dict[str, float]  # tuned parameters, config units
    repeat_speeds_cm_s: Sequence[float]
    is_seed_point: bool

    @property
    def mean_cm_s(self) -> float:
        finite = [s for s in self.repeat_speeds_cm_s if np.isfinite(s)]
        return float(np.mean(finite)) if finite else float("nan")


def plot_history(points: Sequence[EvaluationPoint], title: str, path: Path | str) -> Path:
    """Mean speed per evaluation, repeats as error bars (min to max), best-so-far line."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5), constrained_layout=True)
    x = np.array([p.number + 1 for p in points])
    mean = np.array([p.mean_cm_s for p in points])
    lo = np.array([mean[i] - np.nanmin(p.repeat_speeds_cm_s) for i, p in enumerate(points)])
    hi = np.array([np.nanmax(p.repeat_speeds_cm_s) - mean[i] for i, p in enumerate(points)])
    seed = np.array([p.is_seed_point for p in points], dtype=bool)
    for mask, label, marker, colour in (
        (seed, "seed point (random)", "s", "tab:gray"),
        (~seed, "BO evaluation", "o", "tab:blue"),
    ):
        if mask.any():
            ax.errorbar(
                x[mask],
                mean[mask],
                yerr=[lo[mask], hi[mask]],
                fmt=marker,
                color=colour,
                ecolor=colour,
                elinewidth=1,
                capsize=3,
                markersize=6,
                label=label,
            )
    best = np.fmax.accumulate(np.where(np.isfinite(mean), mean, -np.inf))
    ax.step(x, best, where="post", color="tab:red", linewidth=2, label="best so far")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("mean speed (cm/s)")
    ax.set_xticks(x)
    ax.set_title(f"{title}: optimisation history")
    ax.legend(loc="lower right")
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_speed_vs_params(
    points: Sequence[EvaluationPoint],
    tuned: Sequence[str],
    units: dict[str, str],
    title: str,
    path: Path | str,
) -> Path:
    """One panel per tuned parameter: mean speed of each evaluation against its value."""
    plt = pyplot()
    n = max(1, len(tuned))
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.8), sharey=True, constrained_layout=True)
    axes = np.atleast_1d(axes)
    mean = np.array([p.mean_cm_s for p in points])
    order = np.argsort(-np.nan_to_num(mean, nan=-np.inf))
    best_index = order[0] if len(order) else None
    for k, (ax, symbol) in enumerate(zip(axes, tuned, strict=False)):
        values = np.array([p.params.get(symbol, np.nan) for p in points])
        sc = ax.scatter(values, mean, c=[p.number for p in points], cmap="viridis", s=40)
        if best_index is not None:
            ax.scatter(
                values[best_index],
                mean[best_index],
                s=160,
                facecolors="none",
                edgecolors="tab:red",
                linewidths=2,
                label="best",
            )
            if k == 0:
                ax.legend(loc="best")
        ax.set_xlabel(f"{symbol} ({units.get(symbol, '')})")
    axes[0].set_ylabel("mean speed (cm/s)")
    fig.colorbar(sc, ax=list(axes), label="evaluation", shrink=0.9)
    fig.suptitle(f"{title}: speed against each tuned parameter")
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path
