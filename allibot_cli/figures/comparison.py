"""Simulation against hardware for one terrain: tuned speeds and parameters side by side."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from allibot_cli.figures._style import pyplot, save


@dataclass(frozen=True)
class TunedResult:
    study: str
    backend: str
    mean_cm_s: float
    sd_cm_s: float
    params: dict[str, float]


def plot_sim_vs_hw(
    terrain: str, results: Sequence[TunedResult], units: dict[str, str], path: Path | str
) -> Path:
    """Left: tuned speed (mean +- sd) per backend. Right: the tuned parameters, grouped."""
    plt = pyplot()
    symbols = sorted({s for r in results for s in r.params})
    fig, axes = plt.subplots(1, 1 + len(symbols), figsize=(3.2 * (1 + len(symbols)), 4))
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.2, top=0.83, wspace=0.4)
    axes = np.atleast_1d(axes)
    colours = ["tab:blue", "tab:orange", "tab:purple", "tab:green"][: len(results)]
    # Two studies may share a backend: the study name tells them apart.
    labels = [f"{r.backend}\n{r.study}" for r in results]
    bars = axes[0].bar(
        labels,
        [r.mean_cm_s for r in results],
        yerr=[r.sd_cm_s for r in results],
        capsize=5,
        color=colours,
    )
    # Inside the bar: above it the error bar would cross the number.
    axes[0].bar_label(
        bars,
        labels=[f"{r.mean_cm_s:.2f}" for r in results],
        label_type="center",
        color="white",
        fontweight="bold",
    )
    axes[0].set_ylabel("tuned mean speed (cm/s)")
    axes[0].set_title("speed (mean ± sd)")
    # One panel per parameter: amplitudes (deg) and the period (s) do not share a scale.
    for ax, symbol in zip(axes[1:], symbols, strict=True):
        values = [r.params.get(symbol, np.nan) for r in results]
        bars = ax.bar(labels, values, color=colours)
        ax.bar_label(bars, labels=[f"{v:.3g}" for v in values], padding=2)
        ax.margins(y=0.12)  # room for the numbers under the title
        ax.set_ylabel(f"{symbol} ({units.get(symbol, '')})")
        ax.set_title(f"tuned {symbol}")
    fig.suptitle(
        f"{terrain}: simulation against hardware (" + ", ".join(r.study for r in results) + ")"
    )
    path = Path(path)
    save(fig, path)
    return path
