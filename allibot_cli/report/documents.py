"""``allibot report --out DIR``: report.md, a self-contained report.html, report.json and the PNGs.

The HTML embeds every figure as a base64 ``data:`` URI, so the one file opens in a browser with
nothing beside it; the Markdown links the PNGs next to it.
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from allibot_cli.errors import UsageError
from allibot_cli.report.figures import Figure, comparison_figures, study_figures
from allibot_cli.report.gather import Report, StudyReport
from allibot_cli.report.table import COLUMNS, format_params, markdown_table, row_cells

CRITERION = (
    "Tuned speed: the robust best, the visited point with the highest lower confidence bound "
    "of its mean speed (mean − 1.645 × pooled repeat sd / √n), shown as mean ± sd over its "
    "repeats. Baseline: the terrain's hand-tuned parameters when they were evaluated, otherwise "
    "the mean ± sd of the random seed points' mean speeds. Factor: tuned / baseline."
)


@dataclass(frozen=True)
class WrittenReport:
    markdown: Path
    html: Path
    json: Path
    figures: list[Figure]


def _details(row: StudyReport) -> list[str]:
    space = ", ".join(
        f"{k} [{lo:g}, {hi:g}] {row.units[k]}" for k, (lo, hi) in row.search_space.items()
    )
    lines = [
        f"- sampler {row.sampler}, {row.seed_points} seed points, {row.repeats} repeats per "
        f"point, {row.evaluations}/{row.budget} evaluations",
        f"- search space: {space}; fixed: {format_params(row.fixed_params, row.units)}",
        f"- tuned point (trial {row.tuned_trial}): {format_params(row.tuned_params, row.units)}",
    ]
    lines += [f"- note: {n}" for n in row.notes]
    return lines


def markdown(report: Report, figures: Sequence[Figure], made_at: str) -> str:
    out = [
        "# allibot report",
        "",
        f"Database `{report.where}`, {len(report.studies)} studies, made {made_at}.",
        "",
        *markdown_table(report.studies),
        "",
        CRITERION,
        "",
    ]
    for line in report.skipped:
        out += [f"Left out: {line}", ""]
    for row in report.studies:
        out += [f"## {row.study}", "", *_details(row), ""]
        for fig in figures:
            if fig.study == row.study:
                out += [f"![{fig.caption}]({fig.path.name})", "", f"*{fig.caption}*", ""]
    shared = [f for f in figures if f.study is None]
    if shared:
        out += ["## Simulation against hardware", ""]
        for fig in shared:
            out += [f"![{fig.caption}]({fig.path.name})", "", f"*{fig.caption}*", ""]
    return "\n".join(out).rstrip() + "\n"


STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; color: #222; }
table { border-collapse: collapse; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 4px 8px; text-align: left; vertical-align: top; }
th { background: #eee; }
figure { margin: 1.5em 0; }
img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-style: italic; color: #555; }
"""


def _img(fig: Figure) -> str:
    data = base64.b64encode(fig.path.read_bytes()).decode("ascii")
    caption = html.escape(fig.caption)
    return (
        f'<figure><img src="data:image/png;base64,{data}" alt="{caption}">'
        f"<figcaption>{caption}</figcaption></figure>"
    )


def html_page(report: Report, figures: Sequence[Figure], made_at: str) -> str:
    e = html.escape
    head = "".join(f"<th>{e(c)}</th>" for c in COLUMNS)
    body_rows = "".join(
        "<tr>" + "".join(f"<td>{e(c)}</td>" for c in row_cells(r)) + "</tr>" for r in report.studies
    )
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8"><title>allibot report</title>',
        f"<style>{STYLE}</style></head><body>",
        "<h1>allibot report</h1>",
        f"<p>Database <code>{e(report.where)}</code>, {len(report.studies)} studies, "
        f"made {e(made_at)}.</p>",
        f"<table><thead><tr>{head}</tr></thead><tbody>{body_rows}</tbody></table>",
        f"<p>{e(CRITERION)}</p>",
    ]
    parts += [f"<p>Left out: {e(line)}</p>" for line in report.skipped]
    for row in report.studies:
        parts.append(f"<h2>{e(row.study)}</h2><ul>")
        parts += [f"<li>{e(line.removeprefix('- '))}</li>" for line in _details(row)]
        parts.append("</ul>")
        parts += [_img(f) for f in figures if f.study == row.study]
    shared = [f for f in figures if f.study is None]
    if shared:
        parts.append("<h2>Simulation against hardware</h2>")
        parts += [_img(f) for f in shared]
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def draw_study_figures(rows: Sequence[StudyReport], out: Path) -> list[Figure]:
    """Every study's figures; studies are drawn in parallel processes, one per core.

    Drawing is matplotlib's CPU work, independent per study; forked workers inherit the
    imported modules, so they start in milliseconds.
    """
    import multiprocessing
    import os
    from concurrent.futures import ProcessPoolExecutor

    workers = min(len(rows), os.cpu_count() or 1)
    if workers < 2 or "fork" not in multiprocessing.get_all_start_methods():
        return [f for row in rows for f in study_figures(row, out)]
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as pool:
        drawn = list(pool.map(study_figures, rows, [out] * len(rows)))
    return [f for figures in drawn for f in figures]


def write_report(report: Report, out: Path | str) -> WrittenReport:
    """Draw every figure into ``out`` and write report.md, report.html and report.json."""
    from allibot_cli.store import json_safe

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--out {out}: cannot create the directory ({exc.strerror})") from None
    figures = draw_study_figures(report.studies, out)
    figures += comparison_figures(report.studies, out)
    made_at = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    md = out / "report.md"
    md.write_text(markdown(report, figures, made_at), encoding="utf-8")
    page = out / "report.html"
    page.write_text(html_page(report, figures, made_at), encoding="utf-8")
    data = out / "report.json"
    payload = {
        "database": report.where,
        "studies": [r.to_json() for r in report.studies],
        "skipped": report.skipped,
        "figures": [{"file": f.path.name, "study": f.study, "caption": f.caption} for f in figures],
    }
    data.write_text(json.dumps(json_safe(payload), indent=2), encoding="utf-8")
    return WrittenReport(md, page, data, figures)
