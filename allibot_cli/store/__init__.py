"""allibot's trial store: its own tables beside Optuna's, in one database.

Open a store from the CLI's ``--db FILE`` / ``--storage URL``::

    from allibot_cli.store import open_store, storage_url, runs_of_trial

    with open_store(storage_url(db="allibot.db")) as store:
        with store.session() as session:
            runs = runs_of_trial(session, "flat-high-friction-sim", 3)
        optuna_storage = store.optuna_storage()

Importing this package imports SQLAlchemy and numpy (not Optuna); the CLI imports it inside
commands. Every allibot table module is imported here, so ``Base.metadata`` is complete.
"""

from allibot_cli.store import calibrations  # noqa: F401  (registers allibot_calibrations on Base)
from allibot_cli.store.base import TABLE_PREFIX, Base
from allibot_cli.store.database import (
    DEFAULT_DB,
    Store,
    display_url,
    engine_kwargs,
    open_store,
    storage_url,
)
from allibot_cli.store.runs import (
    MEASURED_OUTCOMES,
    RunRecord,
    count_measured_runs,
    json_safe,
    measured_repeats,
    record_from_result,
    result_from_record,
    runs_of_study,
    runs_of_trial,
    study_names_with_runs,
    terrain_sha256,
)

__all__ = [
    "DEFAULT_DB",
    "MEASURED_OUTCOMES",
    "TABLE_PREFIX",
    "Base",
    "RunRecord",
    "Store",
    "count_measured_runs",
    "display_url",
    "engine_kwargs",
    "json_safe",
    "measured_repeats",
    "open_store",
    "record_from_result",
    "result_from_record",
    "runs_of_study",
    "runs_of_trial",
    "storage_url",
    "study_names_with_runs",
    "terrain_sha256",
]
