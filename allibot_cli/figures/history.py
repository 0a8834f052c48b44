"""Optimisation history (the paper's figure 11) and speed against each tuned parameter."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from allibot_cli.figures._style import pyplot, save


@dataclass(frozen=True)
class EvaluationPoint:
    """One completed evaluation as the figures need it."""

    number: int  # evaluation index in the study, from 0
    params: dict[str, float]  # tuned parameters, config units
    repeat_speeds_cm_s: Sequence[float]
    is_seed_point: bool
    # Where the point came from when not the sampler: "baseline", "enqueued", "warm start".
    origin: str = ""
    trial_number: int | None = None  # the Optuna trial, when it differs from ``number``

    @property
    def mean_cm_s(self) -> float:
        finite = [s for s in self.repeat_speeds_cm_s if np.isfinite(s)]
        return float(np.mean(finite)) if finite else float("nan")


# (label, marker, colour) per kind of evaluation, in legend order.
_KINDS = {
    "seed": ("seed point (random)", "s", "tab:gray"),
    "baseline": ("hand-tuned baseline", "D", "tab:green"),
    "enqueued": ("given point (--enqueue)", "^", "tab:purple"),
    "warm start": ("warm start", "v", "tab:brown"),
    "model": ("BO evaluation", "o", "tab:blue"),
}


def _kind(p: EvaluationPoint) -> str:
    if p.origin in _KINDS:
        return p.origin
    return "seed" if p.is_seed_point else "model"


def plot_history(
    points: Sequence[EvaluationPoint],
    title: str,
    path: Path | str,
    highlight: int | None = None,
    highlight_label: str = "robust best",
) -> Path:
    """Mean speed per evaluation, repeats as error bars (min to max), best-so-far line.

    ``highlight`` is the ``number`` of an evaluation to ring (the reported best).
    """
    plt = pyplot()
    # Fixed margins: constrained layout draws every figure twice (the report draws many).
    fig, ax = plt.subplots(figsize=(8, 5))
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.25, top=0.92)
    x = np.array([p.number + 1 for p in points])
    mean = np.array([p.mean_cm_s for p in points])
    lo = np.array(
        [
            mean[i] - np.nanmin(p.repeat_speeds_cm_s) if len(p.repeat_speeds_cm_s) else 0.0
            for i, p in enumerate(points)
        ]
    )
    hi = np.array(
        [
            np.nanmax(p.repeat_speeds_cm_s) - mean[i] if len(p.repeat_speeds_cm_s) else 0.0
            for i, p in enumerate(points)
        ]
    )
    kinds = np.array([_kind(p) for p in points])
    for kind, (label, marker, colour) in _KINDS.items():
        mask = kinds == kind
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
    if len(x):
        best = np.fmax.accumulate(np.where(np.isfinite(mean), mean, -np.inf))
        ax.step(x, best, where="post", color="tab:red", linewidth=2, label="best mean so far")
    if highlight is not None:
        idx = [i for i, p in enumerate(points) if p.number == highlight]
        if idx:
            ax.scatter(
                x[idx],
                mean[idx],
                s=220,
                facecolors="none",
                edgecolors="tab:red",
                linewidths=2,
                zorder=5,
                label=highlight_label,
            )
    ax.set_xlabel("evaluation (error bars: min to max over its repeats)")
    ax.set_ylabel("mean speed (cm/s)")
    if len(x) <= 30:
        ax.set_xticks(x)
    ax.set_title(f"{title}: optimisation history")
    # Below the axes: inside, it would hide the points of a long study.
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=4, fontsize=8, frameon=False)
    path = Path(path)
    save(fig, path)
    return path


def plot_speed_vs_params(
    points: Sequence[EvaluationPoint],
    tuned: Sequence[str],
    units: dict[str, str],
    title: str,
    path: Path | str,
    highlight: int | None = None,
    highlight_label: str = "robust best",
) -> Path:
    """One panel per tuned parameter: mean speed of each evaluation against its value.

    ``highlight`` is the ``number`` of the evaluation to ring; by default the highest mean.
    """
    from matplotlib.ticker import MaxNLocator

    plt = pyplot()
    n = max(1, len(tuned))
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.8), sharey=True)
    fig.subplots_adjust(left=0.24 / n, right=0.9, bottom=0.15, top=0.87, wspace=0.08)
    axes = np.atleast_1d(axes)
    mean = np.array([p.mean_cm_s for p in points])
    numbers = [p.number for p in points]
    if highlight is not None and highlight in numbers:
        best_index: int | None = numbers.index(highlight)
    else:
        order = np.argsort(-np.nan_to_num(mean, nan=-np.inf))
        best_index = int(order[0]) if len(order) else None
        highlight_label = "highest mean"
    sc = None
    for k, (ax, symbol) in enumerate(zip(axes, tuned, strict=False)):
        values = np.array([p.params.get(symbol, np.nan) for p in points])
        sc = ax.scatter(
            values, mean, c=[p.number + 1 for p in points], cmap="viridis", s=40, zorder=3
        )
        if best_index is not None:
            ax.scatter(
                values[best_index],
                mean[best_index],
                s=180,
                facecolors="none",
                edgecolors="tab:red",
                linewidths=2,
                label=highlight_label,
                zorder=4,
            )
            if k == 0:
                ax.legend(loc="best", fontsize=8)
        ax.set_xlabel(f"{symbol} ({units.get(symbol, '')})")
    axes[0].set_ylabel("mean speed (cm/s)")
    if sc is not None:
        bar = fig.colorbar(sc, cax=fig.add_axes((0.92, 0.15, 0.015, 0.72)), label="evaluation")
        bar.locator = MaxNLocator(integer=True)
        bar.update_ticks()
    fig.suptitle(f"{title}: speed against each tuned parameter")
    path = Path(path)
    save(fig, path)
    return path
