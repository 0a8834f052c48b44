"""``allibot db check`` / ``allibot db upgrade``: both schemas of the trial database.

allibot's tables have allibot's Alembic revisions; Optuna's tables have Optuna's (its own
``alembic_version``). A database is ready when both are at the installed code's head.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sqlalchemy.engine import make_url

from allibot_cli.errors import StorageError
from allibot_cli.store import schema
from allibot_cli.store.database import display_url, engine_kwargs, open_store


@dataclass(frozen=True)
class DatabaseStatus:
    where: str
    allibot: schema.SchemaStatus
    optuna_current: str | None  # None: Optuna's tables are not there yet
    optuna_head: str

    @property
    def is_current(self) -> bool:
        return self.allibot.is_current and self.optuna_current == self.optuna_head


def _optuna_storage(url: str, create: bool):
    import optuna

    return optuna.storages.RDBStorage(
        url,
        engine_kwargs=engine_kwargs(url),
        skip_compatibility_check=True,
        skip_table_creation=not create,
    )


def _optuna_versions(storage) -> tuple[str | None, str]:
    head = storage.get_head_version()
    try:
        current = storage.get_current_version()
    except Exception:  # no alembic_version table: Optuna never used this database
        current = None
    return current, head


def check_database(url: str) -> DatabaseStatus:
    """Both schemas' revisions, without writing anything."""
    parsed = make_url(url)
    if parsed.get_backend_name() == "sqlite" and not Path(parsed.database or "").is_file():
        raise StorageError(f"--db {parsed.database}: no such database file")
    with open_store(url, upgrade=False) as store, store.engine.connect() as connection:
        allibot = schema.schema_status(connection)
    storage = _optuna_storage(url, create=False)
    try:
        current, head = _optuna_versions(storage)
    finally:
        storage.engine.dispose()
    return DatabaseStatus(display_url(url), allibot, current, head)


def upgrade_database(url: str) -> DatabaseStatus:
    """Bring allibot's tables and Optuna's to the installed code's revisions."""
    with open_store(url, upgrade=True):
        pass
    storage = _optuna_storage(url, create=True)
    try:
        current, head = _optuna_versions(storage)
        if current != head:
            storage.upgrade()
    finally:
        storage.engine.dispose()
    return check_database(url)
