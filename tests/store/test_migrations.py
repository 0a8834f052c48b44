"""allibot's Alembic chain in a database it shares with Optuna."""

from __future__ import annotations

import hashlib
import sqlite3

import optuna
import pytest
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import create_engine, inspect

from allibot_cli.errors import StorageError
from allibot_cli.store import Base, open_store, schema, storage_url


def allibot_tables(url: str) -> set[str]:
    engine = create_engine(url)
    try:
        return {t for t in inspect(engine).get_table_names() if t.startswith("allibot_")}
    finally:
        engine.dispose()


def schema_diff(url: str) -> list:
    """Alembic's comparison of allibot's models with the migrated schema (empty = agree)."""
    tables = set(Base.metadata.tables)
    engine = create_engine(url)
    try:
        with engine.connect() as conn:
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
            return compare_metadata(context, Base.metadata)
    finally:
        engine.dispose()


def test_one_head_and_every_revision_has_a_downgrade():
    script = ScriptDirectory.from_config(schema.alembic_config())
    assert len(script.get_heads()) == 1
    revisions = list(script.walk_revisions())
    assert revisions[-1].revision == "0001" and revisions[-1].down_revision is None
    for rev in revisions:
        assert callable(getattr(rev.module, "downgrade", None)), rev.revision


def test_upgrade_downgrade_upgrade_beside_optuna(tmp_path):
    url = storage_url(tmp_path / "trials.db")
    # Optuna first, as a user's existing optuna file would be.
    study = optuna.create_study(storage=url, study_name="theirs")
    study.enqueue_trial({"x": 1.0})

    with open_store(url) as store:
        assert (
            store.optuna_storage().get_current_version()
            == store.optuna_storage().get_head_version()
        )
    assert allibot_tables(url) == set(Base.metadata.tables) | {schema.VERSION_TABLE}
    assert schema_diff(url) == []

    engine = create_engine(url)
    with engine.connect() as conn:
        schema.downgrade(conn, "base")
    assert allibot_tables(url) == {schema.VERSION_TABLE}
    with engine.connect() as conn:
        assert schema.current_revision(conn) is None
        schema.upgrade(conn)
        assert schema.current_revision(conn) == schema.head_revision()
    engine.dispose()
    assert schema_diff(url) == []

    # Optuna's own tables and version were never touched.
    storage = optuna.storages.RDBStorage(url)
    assert storage.get_current_version() == storage.get_head_version()
    waiting = optuna.load_study(study_name="theirs", storage=url).trials[0]
    assert waiting.system_attrs["fixed_params"] == {"x": 1.0}
    con = sqlite3.connect(tmp_path / "trials.db")
    assert con.execute("SELECT count(*) FROM alembic_version").fetchone() == (1,)
    con.close()


def test_a_database_from_a_newer_allibot_is_refused_untouched(tmp_path):
    path = tmp_path / "future.db"
    url = storage_url(path)
    open_store(url).close()
    con = sqlite3.connect(path)
    con.execute(f"UPDATE {schema.VERSION_TABLE} SET version_num = '9999'")
    con.commit()
    con.close()
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    with pytest.raises(StorageError, match="revision 9999, newer than this allibot"):
        open_store(url)
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before


def test_migrations_ship_inside_the_package():
    # allibot_cli/migrations links to the top-level migrations/, so a wheel carries them.
    versions = schema.migrations_dir() / "versions"
    assert (schema.migrations_dir() / "env.py").is_file()
    assert (versions / "0001_runs.py").is_file()


def test_a_wheel_install_finds_its_migrations(tmp_path):
    """Installed from a wheel (not editable, another working directory), a new file migrates."""
    import shutil
    import subprocess
    import sys
    import zipfile
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    source = tmp_path / "source"  # build a copy: the build writes build/ beside the sources
    skip = shutil.ignore_patterns(".git", ".venv", "build", "*.egg-info", "__pycache__", "*.db")
    shutil.copytree(root, source, symlinks=True, ignore=skip)
    dist = str(tmp_path / "dist")
    pip_wheel = ["-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w", dist]
    built = subprocess.run(
        [sys.executable, *pip_wheel, str(source)],
        capture_output=True,
        text=True,
    )
    assert built.returncode == 0, built.stderr
    (wheel,) = (tmp_path / "dist").glob("allibot-*.whl")
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = (
        "import allibot_cli, sys\n"
        "from allibot_cli.store import open_store, storage_url, schema\n"
        "store = open_store(storage_url('new.db'))\n"
        "with store.engine.connect() as c:\n"
        "    print(allibot_cli.__file__, schema.current_revision(c))\n"
    )
    work = tmp_path / "elsewhere"
    work.mkdir()
    proc = subprocess.run(
        [sys.executable, "-c", code],
        cwd=work,
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"},
    )
    assert proc.returncode == 0, proc.stderr
    module_file, revision = proc.stdout.split()
    assert module_file.startswith(str(site))
    assert revision == schema.head_revision()
