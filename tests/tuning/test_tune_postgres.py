"""The same study on a real PostgreSQL server: allibot's tables migrated into Optuna's database,
and two workers meeting the budget exactly."""

from __future__ import annotations

import optuna
import pytest
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext
from sqlalchemy import create_engine, inspect

from allibot_cli.store import Base, open_store, schema
from tests.tuning.course import short_course
from tests.tuning.invariants import assert_study_consistent

pytestmark = pytest.mark.postgres


def test_migrations_on_postgres(postgres_url):
    with open_store(postgres_url) as store, store.engine.connect() as conn:
        assert schema.current_revision(conn) == schema.head_revision()
        tables = set(Base.metadata.tables)
        context = MigrationContext.configure(
            conn,
            opts={
                "include_name": lambda name, type_, parents: type_ != "table" or name in tables,
                "include_object": lambda obj, name, type_, reflected, other: (
                    type_ != "table" or name in tables
                ),
                "compare_type": True,
            },
        )
        assert compare_metadata(context, Base.metadata) == []
    storage = optuna.storages.RDBStorage(postgres_url)
    assert storage.get_current_version() == storage.get_head_version()
    engine = create_engine(postgres_url)
    names = set(inspect(engine).get_table_names())
    engine.dispose()
    assert {"allibot_runs", "allibot_alembic_version", "trials", "alembic_version"} <= names


@pytest.mark.slow
def test_two_workers_on_postgres_meet_the_budget(cli, tmp_path, postgres_url):
    course = short_course(tmp_path, name="pg-course", timeout_s=6.0)
    proc = cli(
        "tune",
        "--terrain",
        str(course),
        "--storage",
        postgres_url,
        "--workers",
        "2",
        "--budget",
        "8",
        "--repeats",
        "2",
    )
    assert proc.returncode == 0, proc.stderr
    assert "8/8 evaluations complete" in proc.stdout
    study = assert_study_consistent(postgres_url, "pg-course-sim", budget=8, repeats=2)
    assert len(study.trials) == 8  # none lost, none surplus
    assert len({t.system_attrs["allibot:pid"] for t in study.trials}) == 2

    check = cli("db", "check", "--storage", postgres_url)
    assert check.returncode == 0, check.stderr
    assert f"allibot schema {schema.head_revision()} (current)" in check.stdout
    assert "optuna schema" in check.stdout and check.stdout.count("(current)") == 2
