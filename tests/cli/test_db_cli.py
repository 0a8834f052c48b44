"""`allibot db check` and `allibot db upgrade` on real SQLite files."""

from __future__ import annotations

import sqlite3

import optuna
from sqlalchemy import create_engine

from allibot_cli.store import schema, storage_url
from tests.conftest import assert_user_error


def test_upgrade_creates_both_schemas_and_check_reports_them(cli, tmp_path):
    proc = cli("db", "upgrade", "--db", "trials.db")
    assert proc.returncode == 0, proc.stderr
    check = cli("db", "check", "--db", "trials.db")
    assert check.returncode == 0, check.stderr
    head = schema.head_revision()
    assert f"trials.db: allibot schema {head} (current)" in check.stdout
    optuna_head = optuna.storages.RDBStorage(storage_url(tmp_path / "trials.db")).get_head_version()
    assert f"trials.db: optuna schema {optuna_head} (current)" in check.stdout


def test_check_reports_an_old_schema_and_upgrade_brings_it_up(cli, tmp_path):
    db = tmp_path / "old.db"
    engine = create_engine(storage_url(db))
    with engine.connect() as conn:
        schema.upgrade(conn, "0001")
    engine.dispose()
    optuna.storages.RDBStorage(storage_url(db))  # Optuna's tables, current

    check = cli("db", "check", "--db", str(db))
    assert check.returncode == 1
    assert f"allibot schema 0001 (behind, the code is at {schema.head_revision()})" in check.stdout
    assert "allibot db upgrade" in check.stderr
    assert cli("db", "upgrade", "--db", str(db)).returncode == 0
    assert cli("db", "check", "--db", str(db)).returncode == 0


def test_check_writes_nothing_and_refuses_what_it_cannot_read(cli, tmp_path):
    assert_user_error(cli("db", "check", "--db", "absent.db"), "absent.db", "no such database")
    assert not (tmp_path / "absent.db").exists()
    db = tmp_path / "future.db"
    assert cli("db", "upgrade", "--db", str(db)).returncode == 0
    con = sqlite3.connect(db)
    con.execute(f"UPDATE {schema.VERSION_TABLE} SET version_num = 'ffff'")
    con.commit()
    con.close()
    assert_user_error(cli("db", "check", "--db", str(db)), "revision ffff", "newer")
