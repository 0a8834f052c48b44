"""The bench's figures: convergence curves (as the paper's figure 9) and box plots per budget."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from allibot_cli.figures._style import pyplot

MAX_COLUMNS = 3
COLOURS = {"gp": "tab:blue", "tpe": "tab:orange", "random": "tab:gray", "cmaes": "tab:green"}


def _label(sampler: str, ks: int | None) -> str:
    return sampler if ks is None else f"{sampler}, K_S={ks}"


def _nan(values: list[float | None]) -> np.ndarray:
    return np.array([math.nan if v is None else v for v in values], dtype=float)


def plot_convergence(result: dict[str, Any], path: Path) -> Path:
    """Best-so-far fraction of the reference against evaluations, median and IQR band.

    One panel per K_S; random search (which has no K_S) is drawn in each. Markers at the
    budgets are the re-evaluated fractions of the chosen points (median, bars = IQR).
    """
    plt = pyplot()
    s = result["settings"]
    ks_values = s["seed_points"]
    fig, axes = plt.subplots(
        1,
        len(ks_values),
        figsize=(max(7.5, 5.2 * len(ks_values) + 0.6), 5.0),
        sharey=True,
        squeeze=False,
        constrained_layout=True,
    )
    summary = result["summary"]
    samplers = s["samplers"]
    for ax, ks in zip(axes[0], ks_values, strict=True):
        for j, curve in enumerate(c for c in result["curves"] if c["seed_points"] in (ks, None)):
            colour = COLOURS.get(curve["sampler"], f"C{j}")
            x = np.array(curve["evaluations"])
            ax.fill_between(
                x, _nan(curve["q1"]), _nan(curve["q3"]), color=colour, alpha=0.18, step="post"
            )
            ax.step(
                x,
                _nan(curve["median"]),
                where="post",
                color=colour,
                linewidth=2,
                label=f"{curve['sampler']}: best so far ({curve['studies']} seeds)",
            )
        for row in summary:
            if row["seed_points"] not in (ks, None) or row["fraction"]["n"] == 0:
                continue
            f = row["fraction"]
            offset = 0.25 * (samplers.index(row["sampler"]) - (len(samplers) - 1) / 2)
            ax.errorbar(
                row["budget"] + offset,
                f["median"],
                yerr=[[f["median"] - f["q1"]], [f["q3"] - f["median"]]],
                fmt="D",
                markersize=6,
                capsize=4,
                color=COLOURS.get(row["sampler"], "black"),
                markeredgecolor="black",
                zorder=5,
            )
        ax.axhline(1.0, color="black", linewidth=0.8)
        ax.axhline(s["target_fraction"], color="black", linewidth=0.8, linestyle="--")
        ax.set_title(f"K_S = {ks}")
        ax.set_xlabel("evaluations")
        ax.set_xlim(0.5, max(s["budgets"]) + 1)
    axes[0][0].set_ylabel("fraction of the reference speed")
    handles, labels = axes[0][0].get_legend_handles_labels()
    from matplotlib.lines import Line2D

    handles.append(Line2D([], [], marker="D", color="black", linestyle="none"))
    labels.append("chosen point re-evaluated (median, IQR)")
    handles.append(Line2D([], [], color="black", linestyle="--", linewidth=0.8))
    labels.append(f"{s['target_fraction']:.0%} of the reference")
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=8)
    _limit_y(axes[0][0], result)
    ref = result["reference"]["speed_cm_s"]
    repeats = f"{s['repeats']} repeat{'s' if s['repeats'] != 1 else ''}"
    fig.suptitle(
        f"{result['terrain']}: fraction of the reference speed ({ref:.2f} cm/s) reached\n"
        f"{repeats} per evaluation; line: median over seeds, band: interquartile range",
        fontsize=10,
    )
    fig.savefig(path)
    plt.close(fig)
    return path


def _limit_y(ax: Any, result: dict[str, Any]) -> None:
    # Early best-so-far values can be far below zero (a gait that walks backwards); show the
    # range where the samplers differ rather than squashing it under one outlier.
    lows = [v for c in result["curves"] for v in c["q1"] if v is not None]
    highs = [v for c in result["curves"] for v in c["q3"] if v is not None]
    highs += [r["fraction"]["q3"] for r in result["summary"] if r["fraction"]["n"]]
    lo = max(min(lows, default=0.0), -0.5)
    hi = max(max(highs, default=1.0), 1.0)
    ax.set_ylim(lo - 0.05, hi + 0.05)


def plot_boxes(result: dict[str, Any], path: Path) -> Path:
    """One panel per budget: the re-evaluated fraction of each study, per sampler and K_S."""
    plt = pyplot()
    budgets = result["settings"]["budgets"]
    cols = min(len(budgets), MAX_COLUMNS)
    rows = math.ceil(len(budgets) / cols)
    panel_width = max(3.5, 0.75 * len(result["curves"]) + 1.5)
    fig, grid = plt.subplots(
        rows,
        cols,
        figsize=(panel_width * cols, 3.6 * rows + 0.6),
        sharey=True,
        squeeze=False,
        constrained_layout=True,
    )
    axes = grid.reshape(1, -1)
    for ax in axes[0][len(budgets) :]:
        ax.set_visible(False)
    sweep = [s for s in result["studies"] if s["role"] == "sweep"]
    groups = [(c["sampler"], c["seed_points"]) for c in result["curves"]]
    rng = np.random.default_rng(0)  # jitter only; the plotted values are the data
    for i, (ax, b) in enumerate(zip(axes[0], budgets, strict=False)):
        data, labels, colours = [], [], []
        for sampler, ks in groups:
            values = [
                st["budgets"][i]["fraction"]
                for st in sweep
                if st["sampler"] == sampler
                and st["seed_points"] == ks
                and st["budgets"][i].get("fraction") is not None
            ]
            data.append(values)
            labels.append(_label(sampler, ks))
            colours.append(COLOURS.get(sampler, "black"))
        positions = np.arange(1, len(data) + 1)
        box = ax.boxplot(
            [d if d else [math.nan] for d in data],
            positions=positions,
            widths=0.55,
            patch_artist=True,
            showfliers=False,
            medianprops={"color": "black", "linewidth": 1.5},
        )
        for patch, colour in zip(box["boxes"], colours, strict=True):
            patch.set_facecolor(colour)
            patch.set_alpha(0.35)
        for x, values, colour in zip(positions, data, colours, strict=True):
            ax.scatter(
                x + rng.uniform(-0.12, 0.12, len(values)),
                values,
                s=16,
                color=colour,
                edgecolors="black",
                linewidths=0.4,
                zorder=3,
            )
        ax.axhline(1.0, color="black", linewidth=0.8)
        ax.set_xticks(positions, labels, rotation=30, ha="right")
        ax.set_title(f"K_E = {b}")
    for row in grid:
        row[0].set_ylabel("chosen point, re-evaluated / reference")
    fig.suptitle(
        f"{result['terrain']}: each study's chosen point, re-evaluated with fresh seeds\n"
        "per budget K_E; one dot per seed",
        fontsize=10,
    )
    fig.savefig(path)
    plt.close(fig)
    return path
