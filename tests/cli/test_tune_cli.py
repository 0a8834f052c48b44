"""`allibot tune` bad input: one line, exit code 2, nothing written."""

from __future__ import annotations

import hashlib
import sqlite3
from pathlib import Path

import optuna
import pytest
import yaml

from allibot_cli.store import schema, storage_url
from tests.conftest import assert_user_error
from tests.tuning.course import short_course


def files(path: Path) -> set[str]:
    return {p.name for p in path.iterdir()}


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_unknown_terrain_sampler_backend_write_nothing(cli, tmp_path):
    before = files(tmp_path)
    assert_user_error(cli("tune", "--terrain", "moon"), "unknown terrain 'moon'", "swim")
    assert_user_error(
        cli("tune", "--sampler", "annealing"), "--sampler 'annealing'", "gp, tpe, random, cmaes"
    )
    proc = cli("tune", "--backend", "mars")
    assert_user_error(proc, "unknown backend 'mars'", "available:", "sim")
    assert files(tmp_path) == before  # no allibot.db


def test_budget_below_seed_points(cli, tmp_path):
    before = files(tmp_path)
    proc = cli("tune", "--budget", "2", "--seed-points", "3")
    assert_user_error(proc, "--budget 2 is smaller than --seed-points 3")
    assert files(tmp_path) == before


def test_unwritable_database_paths(cli, tmp_path):
    (tmp_path / "plain-file").write_text("not a directory")
    before = files(tmp_path)
    assert_user_error(cli("tune", "--db", "no-such-dir/trials.db"), "no-such-dir", "does not exist")
    assert_user_error(cli("tune", "--db", "plain-file/trials.db"), "plain-file", "does not exist")
    assert_user_error(cli("tune", "--db", "."), "not a file")
    assert files(tmp_path) == before


def test_storage_url_that_cannot_connect(cli, tmp_path):
    before = files(tmp_path)
    proc = cli("tune", "--storage", "postgresql://nobody@127.0.0.1:1/nothing")
    assert_user_error(proc, "cannot use database", "127.0.0.1", "refused")
    assert_user_error(cli("tune", "--storage", "nosuchdb://x"), "no database driver")
    assert_user_error(cli("tune", "--storage", "not a url"), "is not a database URL")
    assert files(tmp_path) == before


def test_database_from_a_newer_allibot_is_refused_untouched(cli, tmp_path):
    db = tmp_path / "future.db"
    assert cli("db", "upgrade", "--db", str(db)).returncode == 0
    con = sqlite3.connect(db)
    con.execute(f"UPDATE {schema.VERSION_TABLE} SET version_num = 'f00d'")
    con.commit()
    con.close()
    before = digest(db)
    assert_user_error(cli("tune", "--db", str(db)), "revision f00d", "newer than this allibot")
    assert digest(db) == before


@pytest.mark.slow
def test_resuming_with_another_search_space_is_refused(cli, tmp_path):
    course = short_course(tmp_path)
    first = cli("tune", "--terrain", str(course), "--budget", "3", "--db", "t.db")
    assert first.returncode == 0, first.stderr
    before = digest(tmp_path / "t.db")

    data = yaml.safe_load(course.read_text())
    data["search_space"]["tuned"]["A_K"]["high"] = 30
    course.write_text(yaml.safe_dump(data))
    proc = cli("tune", "--terrain", str(course), "--budget", "5", "--db", "t.db")
    assert_user_error(proc, "A_K [10, 35]", "A_K [10, 30]", "cannot change its search space")

    data["search_space"]["tuned"]["A_K"]["high"] = 35
    data["search_space"]["fixed"]["A_H"] = 25
    course.write_text(yaml.safe_dump(data))
    proc = cli("tune", "--terrain", str(course), "--budget", "5", "--db", "t.db")
    assert_user_error(proc, "A_H=30", "A_H=25", "cannot change its search space")

    data["search_space"]["fixed"]["A_H"] = 30
    course.write_text(yaml.safe_dump(data))
    proc = cli("tune", "--terrain", str(course), "--sampler", "tpe", "--db", "t.db")
    assert_user_error(proc, "--sampler tpe", "created with --sampler gp")
    assert digest(tmp_path / "t.db") == before
    trials = optuna.load_study(
        study_name="short-course-sim", storage=storage_url(tmp_path / "t.db")
    )
    assert len(trials.trials) == 3


def test_enqueue_outside_the_search_space(cli, tmp_path):
    before = files(tmp_path)
    proc = cli("tune", "--enqueue", "A_K=50,A_B=10,T=3")
    assert_user_error(proc, "--enqueue A_K=50,A_B=10,T=3", "A_K=50", "allowed: [10, 35]")
    assert_user_error(cli("tune", "--enqueue", "A_K=20,T=3"), "missing A_B")
    assert_user_error(cli("tune", "--enqueue", "A_H=20,A_K=20,A_B=10,T=3"), "A_H is not a tuned")
    assert files(tmp_path) == before
