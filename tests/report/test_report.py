"""`allibot report --out` on a real small sim study: every number recomputed from the tables.

The expected values below are computed with plain SQL on Optuna's tables (``trials``,
``trial_params``, ``trial_user_attributes``) and allibot's ``allibot_runs``, and the robust-best
criterion is re-derived here, independently of allibot's report and tuning code.
"""

from __future__ import annotations

import base64
import json
import math
import sqlite3
from dataclasses import replace
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from tests.report.study_db import (  # noqa: F401
    BUDGET,
    RANDOM_BUDGET,
    RANDOM_STUDY,
    REPEATS,
    SEED_POINTS,
    STUDY,
    tuned_study,
)

pytestmark = pytest.mark.slow

MEASURED = ("reached", "timeout", "fell", "lost_tracking")
Z = 1.645
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def mean_sd(values: list[float]) -> tuple[float, float]:
    m = sum(values) / len(values)
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1)) if len(values) > 1 else 0
    return m, sd


def expected_row(db: Path, study: str, seed_points: int = SEED_POINTS) -> dict:
    con = sqlite3.connect(db)
    (study_id,) = con.execute(
        "SELECT study_id FROM studies WHERE study_name = ?", (study,)
    ).fetchone()
    trials = con.execute(
        "SELECT trial_id, number FROM trials WHERE study_id = ? AND state = 'COMPLETE' "
        "ORDER BY number",
        (study_id,),
    ).fetchall()
    speeds: dict[int, list[float]] = {}
    for _, number in trials:
        rows = con.execute(
            "SELECT speed_cm_s FROM allibot_runs WHERE study_name = ? AND trial_number = ? "
            f"AND outcome IN ({','.join('?' * len(MEASURED))}) ORDER BY repeat_index",
            (study, number, *MEASURED),
        ).fetchall()
        speeds[number] = [r[0] for r in rows]
    origin = {
        number: json.loads(v)
        for (number, v) in con.execute(
            "SELECT t.number, a.value_json FROM trial_user_attributes a "
            "JOIN trials t ON t.trial_id = a.trial_id WHERE t.study_id = ? AND a.key = 'origin'",
            (study_id,),
        )
    }
    params = {
        number: dict(
            con.execute(
                "SELECT param_name, param_value FROM trial_params WHERE trial_id = ?", (tid,)
            ).fetchall()
        )
        for tid, number in trials
    }
    con.close()

    repeated = [v for v in speeds.values() if len(v) >= 2]
    dof = sum(len(v) - 1 for v in repeated)
    sigma = math.sqrt(sum((len(v) - 1) * mean_sd(v)[1] ** 2 for v in repeated) / dof) if dof else 0
    lcb = {n: mean_sd(v)[0] - Z * sigma / math.sqrt(len(v)) for n, v in speeds.items()}
    best = max(lcb, key=lambda n: (lcb[n], -n))
    tuned = mean_sd(speeds[best])
    hand = [n for n, o in origin.items() if o == "baseline"]
    if hand:
        baseline_trials = hand
        baseline = mean_sd([v for n in hand for v in speeds[n]])
    else:  # the random seed points: the first K_S complete trials the sampler proposed
        numbers = [n for _, n in trials]
        baseline_trials = [n for n in numbers[:seed_points] if n not in origin]
        baseline = mean_sd([mean_sd(speeds[n])[0] for n in baseline_trials])
    return {
        "evaluations": len(trials),
        "tuned_trial": best,
        "tuned": tuned,
        "tuned_n": len(speeds[best]),
        "tuned_params": params[best],
        "baseline_source": "hand-tuned" if hand else "random seed points",
        "baseline_trials": baseline_trials,
        "baseline": baseline,
        "factor": tuned[0] / baseline[0],
    }


@pytest.fixture(scope="module")
def report_run(tuned_study, tmp_path_factory):  # noqa: F811
    from tests.conftest import run_allibot

    out = tmp_path_factory.mktemp("report") / "out"
    proc = run_allibot("report", "--db", str(tuned_study.db), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    return proc, out


@pytest.mark.parametrize(
    ("study", "budget", "repeats"), [(STUDY, BUDGET, REPEATS), (RANDOM_STUDY, RANDOM_BUDGET, 1)]
)
def test_the_table_equals_what_the_database_holds(
    tuned_study,  # noqa: F811
    report_run,
    study,
    budget,
    repeats,
):
    proc, out = report_run
    want = expected_row(tuned_study.db, study)
    assert want["evaluations"] == budget

    data = json.loads((out / "report.json").read_text())
    assert [r["study"] for r in data["studies"]] == sorted([STUDY, RANDOM_STUDY])
    (row,) = [r for r in data["studies"] if r["study"] == study]
    assert row["terrain"] == "report-course"
    assert row["backend"] == "sim" and row["slope_deg"] == 0 and not row["swimming"]
    assert row["evaluations"] == budget and row["repeats"] == repeats
    assert row["tuned_trial"] == want["tuned_trial"]
    assert row["tuned"]["mean_cm_s"] == pytest.approx(want["tuned"][0], abs=1e-12)
    assert row["tuned"]["sd_cm_s"] == pytest.approx(want["tuned"][1], abs=1e-12)
    assert row["tuned"]["n"] == want["tuned_n"]
    assert row["tuned_params"] == pytest.approx(want["tuned_params"], abs=1e-12)
    assert row["baseline_source"] == want["baseline_source"]
    assert row["baseline_trials"] == want["baseline_trials"]
    assert row["baseline"]["mean_cm_s"] == pytest.approx(want["baseline"][0], abs=1e-12)
    assert row["baseline"]["sd_cm_s"] == pytest.approx(want["baseline"][1], abs=1e-12)
    assert row["factor"] == pytest.approx(want["factor"], abs=1e-12)

    # The terminal table, as printed: the same numbers, rounded as shown.
    lines = proc.stdout.splitlines()
    assert lines[0].split()[:4] == ["study", "terrain", "slope", "backend"]
    (printed,) = [ln for ln in lines if ln.startswith(study + " ")]
    tuned_mean, tuned_sd = want["tuned"]
    n = want["tuned_n"]
    shown_n = f"{n} repeat" + ("s" if n != 1 else "")
    assert f"{tuned_mean:.2f} ± {tuned_sd:.2f} (trial {want['tuned_trial']}, {shown_n})" in printed
    assert f"{want['baseline'][0]:.2f} ± {want['baseline'][1]:.2f}" in printed
    trials = ", ".join(map(str, want["baseline_trials"]))
    if want["baseline_source"] == "hand-tuned":
        assert f"hand-tuned (trial {trials}, {repeats} repeats)" in printed
    else:
        assert f"mean of {SEED_POINTS} random seed points (trials {trials})" in printed
    assert f"{want['factor']:.2f}×" in printed
    assert f"{budget}/{budget}" in printed and " 0° " in printed
    p = want["tuned_params"]
    assert f"A_B={p['A_B']:.1f}°, A_K={p['A_K']:.1f}°, T={p['T']:.2f} s" in printed

    md = (out / "report.md").read_text()
    (md_row,) = [ln for ln in md.splitlines() if ln.startswith(f"| {study} |")]
    assert f"{tuned_mean:.2f} ± {tuned_sd:.2f}" in md_row and f"{want['factor']:.2f}×" in md_row


def test_every_figure_is_a_real_png(report_run):
    import cv2

    _, out = report_run
    data = json.loads((out / "report.json").read_text())
    names = sorted(f["file"] for f in data["figures"])
    assert names == sorted(
        f"{study}-{kind}.png"
        for study in (STUDY, RANDOM_STUDY)
        for kind in ("history", "parameters", "trajectories", "gait")
    )
    assert sorted(p.name for p in out.glob("*.png")) == names
    for name in names:
        raw = (out / name).read_bytes()
        assert raw.startswith(PNG_SIGNATURE), name
        image = cv2.imread(str(out / name))
        assert image is not None, name
        h, w = image.shape[:2]
        assert w >= 600 and h >= 400, (name, w, h)
        # Drawn content, not a blank canvas: many colours and real contrast.
        colours = len(np.unique(image.reshape(-1, 3), axis=0))
        assert colours > 100 and image.std() > 20, (name, colours, image.std())


class _Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images: list[str] = []
        self.links: list[str] = []
        self.tables = 0
        self.cells: list[str] = []
        self._in_cell = False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "img":
            self.images.append(attrs.get("src", ""))
        if tag in ("a", "link", "script") and (attrs.get("href") or attrs.get("src")):
            self.links.append(attrs.get("href") or attrs.get("src"))
        if tag == "table":
            self.tables += 1
        self._in_cell = tag == "td"

    def handle_data(self, data):
        if self._in_cell:
            self.cells.append(data)

    def handle_endtag(self, tag):
        if tag == "td":
            self._in_cell = False


def test_the_html_is_self_contained_and_embeds_every_figure(report_run):
    _, out = report_run
    page = _Page()
    page.feed((out / "report.html").read_text(encoding="utf-8"))
    page.close()
    assert page.tables == 1 and not page.links
    pngs = {p.name: p.read_bytes() for p in out.glob("*.png")}
    assert len(page.images) == len(pngs) == 8
    prefix = "data:image/png;base64,"
    embedded = []
    for src in page.images:
        assert src.startswith(prefix), src[:60]
        embedded.append(base64.b64decode(src[len(prefix) :], validate=True))
    assert sorted(embedded) == sorted(pngs.values())
    data = json.loads((out / "report.json").read_text())
    for row in data["studies"]:
        assert row["study"] in page.cells
        assert f"{row['factor']:.2f}×" in page.cells


def test_sim_and_hardware_of_one_terrain_are_drawn_side_by_side(tuned_study, tmp_path):  # noqa: F811
    """The comparison figure, from the real study's row and the same row relabelled as a
    second backend (no hardware study can be tuned here)."""
    import cv2

    from allibot_cli.report import gather_report
    from allibot_cli.report.figures import comparison_figures
    from allibot_cli.store import storage_url

    (row,) = gather_report(storage_url(tuned_study.db), [STUDY]).studies
    assert comparison_figures([row], tmp_path) == []  # one backend: nothing to compare
    hw = replace(row, study="report-course-hw", backend="hw")
    (figure,) = comparison_figures([row, hw], tmp_path)
    assert figure.path.name == "report-course-sim-vs-hw.png"
    image = cv2.imread(str(figure.path))
    assert image is not None and image.shape[1] >= 600 and image.std() > 20
