"""`allibot runs`: the stored runs with the ids `allibot replay` takes."""

from __future__ import annotations

import sqlite3

import pytest

from tests.conftest import assert_user_error
from tests.report.study_db import BUDGET, RANDOM_STUDY, REPEATS, STUDY, tuned_study  # noqa: F401

pytestmark = pytest.mark.slow


def test_every_stored_run_is_listed_with_its_id(cli, tuned_study):  # noqa: F811
    proc = cli("runs", "--db", str(tuned_study.db), "--study", STUDY)
    assert proc.returncode == 0, proc.stderr
    header, *rows = proc.stdout.splitlines()
    assert header.split() == [
        "id", "study", "trial", "repeat", "backend", "terrain", "outcome", "speed", "time",
    ]  # fmt: skip
    con = sqlite3.connect(tuned_study.db)
    stored = con.execute(
        "SELECT id, trial_number, repeat_index, outcome, speed_cm_s FROM allibot_runs "
        "WHERE study_name = ? ORDER BY id",
        (STUDY,),
    ).fetchall()
    con.close()
    assert len(rows) == len(stored) == BUDGET * REPEATS
    for line, (run_id, trial, repeat, outcome, speed) in zip(rows, stored, strict=True):
        cells = line.split()
        assert cells[:7] == [str(run_id), STUDY, str(trial), str(repeat), "sim", "report-course",
                             outcome]  # fmt: skip
        assert cells[7] == f"{speed:.2f}"


def test_without_a_study_every_run_is_listed(cli, tuned_study):  # noqa: F811
    proc = cli("runs", "--db", str(tuned_study.db))
    assert proc.returncode == 0, proc.stderr
    con = sqlite3.connect(tuned_study.db)
    (count,) = con.execute("SELECT count(*) FROM allibot_runs").fetchone()
    con.close()
    rows = proc.stdout.splitlines()[1:]
    assert len(rows) == count and {ln.split()[1] for ln in rows} == {STUDY, RANDOM_STUDY}


def test_an_unknown_study_or_an_empty_database(cli, tuned_study):  # noqa: F811
    assert_user_error(
        cli("runs", "--db", str(tuned_study.db), "--study", "nope"), "--study 'nope'", STUDY
    )
    assert cli("db", "upgrade", "--db", "empty.db").returncode == 0
    assert_user_error(cli("runs", "--db", "empty.db"), "no stored runs in this database")
