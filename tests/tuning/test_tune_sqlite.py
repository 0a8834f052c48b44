"""`allibot tune` on the real simulator into a real SQLite file, as a user runs it."""

from __future__ import annotations

import json
import sqlite3
import subprocess
import sys
from pathlib import Path
from wsgiref.util import setup_testing_defaults

import optuna
import pytest

from allibot_cli.store import storage_url
from tests.tuning.course import short_course
from tests.tuning.invariants import assert_study_consistent

OPTUNA = Path(sys.executable).with_name("optuna")


@pytest.mark.slow
def test_small_study_completes_and_optuna_reads_it_back(cli, tmp_path):
    course = short_course(tmp_path)
    proc = cli("tune", "--terrain", str(course), "--db", "trials.db")
    assert proc.returncode == 0, proc.stderr
    assert "6/6 evaluations complete" in proc.stdout
    assert "best observed  trial" in proc.stdout and "robust best    trial" in proc.stdout
    assert proc.stderr.count("-> ") == 6  # one progress line per finished trial (no terminal)

    url = storage_url(tmp_path / "trials.db")
    study = assert_study_consistent(url, "short-course-sim", budget=6, repeats=1)
    assert study.user_attrs["sampler"] == "gp" and study.user_attrs["seed_points"] == 3
    assert study.user_attrs["search_space"] == {"A_K": [10, 35], "A_B": [0, 40], "T": [2, 6]}
    con = sqlite3.connect(tmp_path / "trials.db")
    assert con.execute("SELECT count(*) FROM allibot_runs").fetchone() == (6,)
    con.close()

    listed = subprocess.run(
        [str(OPTUNA), "studies", "--storage", url, "-f", "json"], capture_output=True, text=True
    )
    assert listed.returncode == 0, listed.stderr
    (entry,) = json.loads(listed.stdout)
    assert entry["name"] == "short-course-sim" and entry["n_trials"] == 6

    # The same command again: the budget is met, nothing more is run.
    again = cli("tune", "--terrain", str(course), "--db", "trials.db")
    assert again.returncode == 0, again.stderr
    assert "this run: 0 evaluations, 0 repeats run" in again.stdout
    assert_study_consistent(url, "short-course-sim", budget=6, repeats=1)

    # A larger budget extends the study.
    more = cli("tune", "--terrain", str(course), "--db", "trials.db", "--budget", "8")
    assert more.returncode == 0, more.stderr
    assert "8/8 evaluations complete" in more.stdout
    assert_study_consistent(url, "short-course-sim", budget=8, repeats=1)


def test_optuna_dashboard_loads_the_file(tmp_path):
    from optuna_dashboard import wsgi

    from allibot_cli.tuning import TuneRequest, tune
    from allibot_cli.tuning.settings import TuneOptions

    url = storage_url(tmp_path / "trials.db")
    course = short_course(tmp_path)
    tune(TuneRequest(str(course), "sim", url, options=TuneOptions(budget=3, seed_points=3)))

    app = wsgi(optuna.storages.RDBStorage(url))
    study_id = optuna.load_study(study_name="short-course-sim", storage=url)._study_id

    def get(path: str) -> tuple[str, dict]:
        environ: dict = {"PATH_INFO": path, "REQUEST_METHOD": "GET"}
        setup_testing_defaults(environ)
        status: list[str] = []
        body = b"".join(app(environ, lambda s, headers, exc=None: status.append(s)))
        return status[0], json.loads(body)

    status, studies = get("/api/studies")
    assert status.startswith("200"), status
    assert [s["study_name"] for s in studies["study_summaries"]] == ["short-course-sim"]
    status, detail = get(f"/api/studies/{study_id}")
    assert status.startswith("200"), status
    assert len(detail["trials"]) == 3
    assert {t["state"] for t in detail["trials"]} == {"Complete"}


@pytest.mark.slow
def test_two_workers_share_one_sqlite_file(cli, tmp_path):
    course = short_course(tmp_path, timeout_s=6.0)
    proc = cli(
        "tune",
        "--terrain",
        str(course),
        "--db",
        "trials.db",
        "--workers",
        "2",
        "--budget",
        "8",
        "--repeats",
        "2",
    )
    assert proc.returncode == 0, proc.stderr
    url = storage_url(tmp_path / "trials.db")
    study = assert_study_consistent(url, "short-course-sim", budget=8, repeats=2)
    pids = {t.system_attrs["allibot:pid"] for t in study.trials}
    assert len(pids) == 2, pids  # both workers evaluated trials
    assert all(t.state.name == "COMPLETE" for t in study.trials)  # no trial lost or surplus
