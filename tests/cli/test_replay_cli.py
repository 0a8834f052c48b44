"""`allibot replay`: which run to replay is checked before any database is opened."""

from __future__ import annotations

from tests.conftest import assert_user_error


def test_replay_needs_a_run(cli, tmp_path):
    assert_user_error(cli("replay"), "give a RUN_ID, or --study NAME and --trial N")
    assert_user_error(cli("replay", "--study", "s"), "give a RUN_ID, or --study NAME and --trial N")
    assert_user_error(
        cli("replay", "3", "--study", "s", "--trial", "1"),
        "give either RUN_ID or --study NAME --trial N, not both",
    )
    assert not (tmp_path / "allibot.db").exists()


def test_replay_help_names_every_way_to_pick_and_show_a_run(cli):
    proc = cli("replay", "--help")
    assert proc.returncode == 0, proc.stderr
    for option in ("--study", "--trial", "--repeat", "--backend", "--plot", "--video", "--json"):
        assert option in proc.stdout
