"""`allibot report`: what a user sees for good and bad databases."""

from __future__ import annotations

import pytest

from tests.conftest import assert_user_error
from tests.report.study_db import STUDY, tuned_study  # noqa: F401


def test_an_empty_database_gets_one_line(cli, tmp_path):
    assert cli("db", "upgrade", "--db", "empty.db").returncode == 0
    assert_user_error(
        cli("report", "--db", "empty.db"), "empty.db: no allibot studies", "allibot tune"
    )


def test_a_missing_database_file_is_not_created(cli, tmp_path):
    assert_user_error(cli("report", "--db", "nothing.db"), "--db nothing.db: no such database file")
    assert not (tmp_path / "nothing.db").exists()


def test_a_study_without_a_complete_evaluation_gets_one_line(cli, tmp_path):
    """A study as `allibot tune` leaves it when its first trial was interrupted."""
    import optuna

    from allibot_cli.config.loading import load_terrain, terrain_text
    from allibot_cli.store import open_store, storage_url, terrain_sha256
    from allibot_cli.tuning.settings import TuneOptions, new_settings

    url = storage_url(tmp_path / "stopped.db")
    terrain = load_terrain("flat-high-friction")
    settings = new_settings(
        terrain, terrain_sha256(terrain_text("flat-high-friction")), "sim", TuneOptions()
    )
    with open_store(url) as store:
        study = optuna.create_study(
            study_name="stopped", storage=store.optuna_storage(), direction="maximize"
        )
        for key, value in settings.to_user_attrs().items():
            study.set_user_attr(key, value)
        trial = study.ask()
        trial.set_user_attr("fail_reason", "interrupted")
        study.tell(trial, state=optuna.trial.TrialState.FAIL)
        store.optuna_storage().engine.dispose()

    assert_user_error(
        cli("report", "--db", "stopped.db", "--study", "stopped"),
        "study 'stopped' has no complete evaluation yet",
    )
    assert_user_error(
        cli("report", "--db", "stopped.db"), "no study has a complete evaluation yet", "stopped"
    )


@pytest.mark.slow
def test_an_unknown_study_is_named_with_the_known_ones(cli, tuned_study):  # noqa: F811
    proc = cli("report", "--db", str(tuned_study.db), "--study", "no-such-study")
    assert_user_error(proc, "--study 'no-such-study': no such study", STUDY)


@pytest.mark.slow
def test_out_must_be_a_directory(cli, tuned_study, tmp_path):  # noqa: F811
    (tmp_path / "taken").write_text("a file")
    proc = cli("report", "--db", str(tuned_study.db), "--out", "taken")
    assert_user_error(proc, "--out taken: exists and is not a directory")
