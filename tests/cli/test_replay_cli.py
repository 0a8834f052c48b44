"""`allibot replay --help` names every way to pick a run and every output."""

from __future__ import annotations


def test_replay_help_lists_its_options(cli):
    proc = cli("replay", "--help")
    assert proc.returncode == 0, proc.stderr
    for option in ("--study", "--trial", "--repeat", "--backend", "--plot", "--video", "--json"):
        assert option in proc.stdout
