"""allibot's schema revisions: Alembic run programmatically from the installed package.

allibot's migrations live beside Optuna's tables in the same database, so they keep their own
version table (``allibot_alembic_version``; Optuna owns ``alembic_version``) and only ever look
at ``Base.metadata`` (see ``migrations/env.py``). The scripts are found through the package
(``allibot_cli/migrations`` links to the top-level ``migrations/``), never through an
``alembic.ini`` in the working directory.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from sqlalchemy.engine import Connection

VERSION_TABLE = "allibot_alembic_version"


def migrations_dir() -> Path:
    return Path(str(resources.files("allibot_cli") / "migrations"))


def alembic_config(connection: Connection | None = None):
    """An Alembic config for allibot's scripts, bound to ``connection`` when given."""
    from alembic.config import Config

    config = Config()
    config.set_main_option("script_location", str(migrations_dir()))
    config.attributes["connection"] = connection
    return config


def _script():
    from alembic.script import ScriptDirectory

    return ScriptDirectory.from_config(alembic_config())


def head_revision() -> str:
    heads = _script().get_heads()
    if len(heads) != 1:  # a packaging bug, not a user error
        raise RuntimeError(f"allibot's migrations have {len(heads)} heads: {heads}")
    return heads[0]


def known_revisions() -> set[str]:
    return {s.revision for s in _script().walk_revisions()}


def current_revision(connection: Connection) -> str | None:
    """The revision recorded in the database, None for a database allibot never touched."""
    from alembic.runtime.migration import MigrationContext

    context = MigrationContext.configure(connection, opts={"version_table": VERSION_TABLE})
    heads = context.get_current_heads()
    return heads[0] if heads else None


@dataclass(frozen=True)
class SchemaStatus:
    current: str | None  # the database's revision, None when allibot has no tables there
    head: str  # the installed code's newest revision
    known: bool  # whether the installed code knows the database's revision

    @property
    def is_current(self) -> bool:
        return self.current == self.head

    @property
    def is_newer_than_code(self) -> bool:
        return self.current is not None and not self.known


def schema_status(connection: Connection) -> SchemaStatus:
    current = current_revision(connection)
    return SchemaStatus(current, head_revision(), current is None or current in known_revisions())


def upgrade(connection: Connection, revision: str = "head") -> None:
    from alembic import command

    command.upgrade(alembic_config(connection), revision)
    connection.commit()


def downgrade(connection: Connection, revision: str) -> None:
    from alembic import command

    command.downgrade(alembic_config(connection), revision)
    connection.commit()
