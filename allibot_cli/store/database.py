"""Open the trial database: from ``--db FILE`` or ``--storage URL``, checked and migrated.

One database holds Optuna's tables and allibot's. :func:`open_store` refuses, with a one-line
:class:`~allibot_cli.errors.StorageError` and without writing anything, a path that cannot be
written, a URL that cannot connect, and a database whose allibot schema is newer than this
allibot; otherwise it brings allibot's tables to the code's revision (a new file is created and
migrated on first use).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sqlalchemy import create_engine
from sqlalchemy.engine import URL, Engine, make_url
from sqlalchemy.exc import ArgumentError, DBAPIError, NoSuchModuleError
from sqlalchemy.orm import Session, sessionmaker

from allibot_cli.errors import StorageError
from allibot_cli.store import schema

DEFAULT_DB = "allibot.db"
# Seconds a SQLite writer waits for another process's write lock (several workers, one file).
SQLITE_BUSY_TIMEOUT_S = 120


def storage_url(db: str | os.PathLike[str] | None = None, storage: str | None = None) -> str:
    """The database URL for ``--db FILE`` or ``--storage URL`` (default ``allibot.db``)."""
    if db is not None and storage is not None:
        raise StorageError("give either --db FILE or --storage URL, not both")
    if storage is None:
        return f"sqlite:///{Path(db if db is not None else DEFAULT_DB)}"
    try:
        url = make_url(storage)
    except ArgumentError:
        raise StorageError(
            f"--storage {storage!r} is not a database URL; for example "
            "sqlite:///allibot.db or postgresql+psycopg://user@host/dbname"
        ) from None
    if url.drivername in ("postgresql", "postgres"):
        # psycopg 3 is what allibot installs; SQLAlchemy's default driver would be psycopg2.
        url = url.set(drivername="postgresql+psycopg")
    return url.render_as_string(hide_password=False)


def display_url(url: str) -> str:
    """The URL without its password, for messages."""
    parsed = make_url(url)
    if parsed.get_backend_name() == "sqlite":
        return parsed.database or ":memory:"
    return parsed.render_as_string(hide_password=True)


def engine_kwargs(url: str) -> dict[str, Any]:
    """Engine options for allibot's and Optuna's engines on the same database."""
    if make_url(url).get_backend_name() == "sqlite":
        return {"connect_args": {"timeout": SQLITE_BUSY_TIMEOUT_S}}
    return {"pool_pre_ping": True}


@dataclass
class Store:
    """An open trial database: allibot's tables (via :meth:`session`) and Optuna's storage."""

    url: str
    engine: Engine
    _sessions: sessionmaker[Session] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._sessions = sessionmaker(self.engine, expire_on_commit=False)

    @property
    def is_sqlite(self) -> bool:
        return self.engine.dialect.name == "sqlite"

    @property
    def sqlite_path(self) -> Path | None:
        return (
            Path(self.engine.url.database) if self.is_sqlite and self.engine.url.database else None
        )

    @contextmanager
    def session(self) -> Iterator[Session]:
        """A session committed on success and rolled back on error."""
        with self._sessions() as session, session.begin():
            yield session

    def optuna_storage(self):
        """Optuna's ``RDBStorage`` on the same database (creates Optuna's tables if missing)."""
        import optuna

        return optuna.storages.RDBStorage(self.url, engine_kwargs=engine_kwargs(self.url))

    def close(self) -> None:
        self.engine.dispose()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _check_sqlite_path(url: URL) -> None:
    database = url.database
    if not database or database == ":memory:":
        raise StorageError("an in-memory SQLite database cannot hold a study; give --db FILE")
    path = Path(database)
    if path.exists():
        if not path.is_file():
            raise StorageError(f"--db {path}: not a file; give the path of a SQLite file")
        if not os.access(path, os.R_OK | os.W_OK):
            raise StorageError(f"--db {path}: the file is not writable")
        directory = path.parent
    else:
        directory = path.parent
        if not directory.is_dir():
            raise StorageError(
                f"--db {path}: directory {directory} does not exist; "
                "create it or choose another path"
            )
    # SQLite writes its journal beside the file.
    if not os.access(directory, os.W_OK | os.X_OK):
        raise StorageError(f"--db {path}: directory {directory} is not writable")


def _create_engine(url: str) -> Engine:
    try:
        engine = create_engine(url, **engine_kwargs(url))
    except (NoSuchModuleError, ImportError) as exc:
        raise StorageError(
            f"--storage {display_url(url)}: no database driver for it ({exc}); "
            "allibot supports sqlite:/// and postgresql+psycopg://"
        ) from None
    return engine


def open_store(url: str, *, upgrade: bool = True) -> Store:
    """Open the database at ``url``; upgrade allibot's tables unless ``upgrade`` is False.

    Raises :class:`StorageError` (nothing written) for an unwritable file, a URL that does not
    connect, or an allibot schema newer than the installed code.
    """
    parsed = make_url(url)
    if parsed.get_backend_name() == "sqlite":
        _check_sqlite_path(parsed)
    engine = _create_engine(url)
    where = display_url(url)
    try:
        with engine.connect() as connection:
            status = schema.schema_status(connection)
            if status.is_newer_than_code:
                raise StorageError(
                    f"{where}: its allibot schema is at revision {status.current}, newer than "
                    f"this allibot knows (up to {status.head}); upgrade allibot to use it"
                )
            if upgrade and not status.is_current:
                schema.upgrade(connection)
    except DBAPIError as exc:
        engine.dispose()
        reason = str(exc.orig).strip().splitlines()[0] if exc.orig else type(exc).__name__
        raise StorageError(f"cannot use database {where}: {reason}") from None
    except BaseException:
        engine.dispose()
        raise
    return Store(url, engine)
