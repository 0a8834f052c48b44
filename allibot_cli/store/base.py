"""The declarative base of allibot's own tables.

Every allibot table is declared on :class:`Base` and prefixed ``allibot_``: the same database
also holds Optuna's tables, and Alembic's comparison of models and schema only looks at
``Base.metadata``. The naming convention gives every constraint and index a stable name, which
batch migrations on SQLite need to find them again.
"""

from __future__ import annotations

from sqlalchemy import MetaData
from sqlalchemy.orm import DeclarativeBase

TABLE_PREFIX = "allibot_"

NAMING_CONVENTION = {
    "ix": "ix_%(table_name)s_%(column_0_N_name)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


class Base(DeclarativeBase):
    metadata = MetaData(naming_convention=NAMING_CONVENTION)
