"""Every bad input of the foundation: one line naming file, field, value and what is allowed,
exit code 2, no traceback."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from allibot_cli.config.loading import terrain_text
from tests.conftest import assert_user_error


def write_terrain(tmp_path: Path, edit) -> Path:
    data = yaml.safe_load(terrain_text("flat-high-friction"))
    edit(data)
    path = tmp_path / "custom.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_unknown_key(cli, tmp_path):
    path = write_terrain(tmp_path, lambda d: d["surface"].update(frictoin=0.5))
    assert_user_error(
        cli("gait", "--terrain", str(path)), "custom.yaml", "surface.frictoin", "unknown key"
    )


def test_knee_bound_of_50_degrees(cli, tmp_path):
    path = write_terrain(tmp_path, lambda d: d["search_space"]["tuned"]["A_K"].update(high=50))
    assert_user_error(
        cli("gait", "--terrain", str(path)), "custom.yaml", "A_K", "50", "allowed: [0, 35] deg"
    )


def test_period_not_positive(cli, tmp_path):
    path = write_terrain(tmp_path, lambda d: d["search_space"]["tuned"]["T"].update(low=0))
    assert_user_error(
        cli("gait", "--terrain", str(path)), "custom.yaml", "tuned.T.low", "allowed: (0, 60] s"
    )


def test_lower_bound_above_upper(cli, tmp_path):
    path = write_terrain(
        tmp_path, lambda d: d["search_space"]["tuned"]["A_B"].update(low=30, high=10)
    )
    assert_user_error(
        cli("gait", "--terrain", str(path)), "custom.yaml", "A_B", "low 30 is above high 10"
    )


def test_set_unknown_parameter(cli):
    assert_user_error(cli("gait", "--set", "A_X=3"), "A_X", "allowed: A_H, A_K, A_B, T, N_dphi")


def test_set_outside_bounds(cli):
    assert_user_error(
        cli("gait", "--terrain", "flat-high-friction", "--set", "A_K=40"),
        "A_K=40",
        "flat-high-friction",
        "allowed: [10, 35] deg",
    )


def test_set_not_a_number(cli):
    assert_user_error(cli("gait", "--set", "A_K=fast"), "A_K=fast", "not a number")


def test_unknown_terrain_lists_the_known(cli):
    assert_user_error(
        cli("gait", "--terrain", "moon"), "moon", "flat-high-friction", "slope+5", "swim"
    )


def test_yaml_syntax_error(cli, tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("name: broken\nsurface: {friction: 1.0\n")
    assert_user_error(
        cli("gait", "--terrain", str(path)), "broken.yaml", "YAML syntax error", "line"
    )


def test_missing_file(cli, tmp_path):
    assert_user_error(
        cli("gait", "--terrain", str(tmp_path / "nope.yaml")), "nope.yaml", "does not exist"
    )


@pytest.mark.parametrize("flag", ["--version", "--help"])
def test_version_and_help(cli, flag):
    proc = cli(flag)
    assert proc.returncode == 0
    assert "allibot" in proc.stdout


def test_unknown_option_is_a_usage_error_without_traceback(cli):
    proc = cli("tune", "--bogus")
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "No such option: --bogus" in proc.stderr
