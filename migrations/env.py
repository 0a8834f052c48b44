"""Alembic environment of allibot's own tables.

The database is shared with Optuna, which owns ``alembic_version`` and its own tables: allibot
keeps its revisions in ``allibot_alembic_version`` and only compares and touches the tables of
its own metadata. SQLite cannot alter most things in place, hence batch mode.
"""

from __future__ import annotations

from alembic import context
from sqlalchemy import create_engine

from allibot_cli.store import Base
from allibot_cli.store.schema import VERSION_TABLE

target_metadata = Base.metadata


def include_name(name, type_, parent_names):
    if type_ == "table":
        return name in target_metadata.tables
    return True


def include_object(obj, name, type_, reflected, compare_to):
    if type_ == "table":
        return name in target_metadata.tables
    table = getattr(obj, "table", None)
    return table is None or table.name in target_metadata.tables


def configure(connection) -> None:
    context.configure(
        connection=connection,
        target_metadata=target_metadata,
        version_table=VERSION_TABLE,
        include_name=include_name,
        include_object=include_object,
        render_as_batch=True,
        compare_type=True,
    )


def run_migrations_online() -> None:
    connection = context.config.attributes.get("connection")
    if connection is not None:
        configure(connection)
        with context.begin_transaction():
            context.run_migrations()
        return
    # The `alembic` command line, pointed at a database with -x url=... or sqlalchemy.url.
    url = context.get_x_argument(as_dictionary=True).get("url") or context.config.get_main_option(
        "sqlalchemy.url"
    )
    engine = create_engine(url)
    with engine.connect() as conn:
        configure(conn)
        with context.begin_transaction():
            context.run_migrations()


if context.is_offline_mode():
    raise SystemExit("allibot's migrations run online only (allibot db upgrade)")
run_migrations_online()
