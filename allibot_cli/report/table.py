"""The results table in the layout of the paper's: one row per study, as text or Markdown.

Speeds are cm/s with two decimals, angles degrees, the period seconds, as in the paper.
"""

from __future__ import annotations

from collections.abc import Sequence

from allibot_cli.report.gather import StudyReport

COLUMNS = (
    "study",
    "terrain",
    "slope",
    "backend",
    "evaluations",
    "baseline (cm/s)",
    "baseline from",
    "tuned (cm/s)",
    "tuned parameters",
    "factor",
)


def format_slope(row: StudyReport) -> str:
    if row.swimming:
        return "water"
    return f"{row.slope_deg:+g}°" if row.slope_deg else "0°"


def format_params(params: dict[str, float], units: dict[str, str]) -> str:
    def one(symbol: str, value: float) -> str:
        unit = units.get(symbol, "")
        if unit == "deg":
            return f"{symbol}={value:.1f}°"
        if unit == "s":
            return f"{symbol}={value:.2f} s"
        return f"{symbol}={value:.3g} {unit}".rstrip()

    return ", ".join(one(k, v) for k, v in sorted(params.items()))


def format_factor(factor: float | None) -> str:
    return "n/a" if factor is None else f"{factor:.2f}×"


def baseline_from(row: StudyReport) -> str:
    if row.baseline is None:
        return "none"
    trials = ", ".join(map(str, row.baseline_trials))
    if row.baseline_source == "hand-tuned":
        label = "trial" if len(row.baseline_trials) == 1 else "trials"
        return f"hand-tuned ({label} {trials}, {plural(row.baseline.n, 'repeat')})"
    label = "trial" if len(row.baseline_trials) == 1 else "trials"
    return f"mean of {plural(row.baseline.n, 'random seed point')} ({label} {trials})"


def plural(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def row_cells(row: StudyReport) -> list[str]:
    tuned = f"{row.tuned.describe()} (trial {row.tuned_trial}, {plural(row.tuned.n, 'repeat')})"
    return [
        row.study,
        row.terrain_name,
        format_slope(row),
        row.backend,
        f"{row.evaluations}/{row.budget}",
        row.baseline.describe() if row.baseline is not None else "-",
        baseline_from(row),
        tuned,
        format_params(row.tuned_params, row.units),
        format_factor(row.factor),
    ]


def text_table(rows: Sequence[StudyReport]) -> list[str]:
    """Aligned columns for a terminal."""
    cells = [list(COLUMNS), *(row_cells(r) for r in rows)]
    widths = [max(len(c[i]) for c in cells) for i in range(len(COLUMNS))]
    lines = ["  ".join(c[i].ljust(widths[i]) for i in range(len(COLUMNS))).rstrip() for c in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return lines


def markdown_table(rows: Sequence[StudyReport]) -> list[str]:
    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

    return [line(COLUMNS), line(["---"] * len(COLUMNS)), *(line(row_cells(r)) for r in rows)]
