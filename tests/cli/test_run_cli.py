"""`allibot run` as a user runs it: per-repeat lines, mean and sd, JSON, errors, Ctrl-C."""

from __future__ import annotations

import json
import os
import signal
import subprocess

import pytest
import yaml

from allibot_cli.backends.sim import model
from allibot_cli.robot import ALLI_BOT, JOINT_NAMES
from tests.backends.terrains import variant_data
from tests.conftest import ALLIBOT, assert_user_error

GAIT = ["--set", "A_K=30", "--set", "A_B=20", "--set", "T=2.5"]


@pytest.fixture
def short_terrain(tmp_path):
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(variant_data("flat-high-friction", course={"timeout_s": 3})))
    return path


@pytest.mark.slow
def test_text_report_has_every_repeat_and_the_mean(cli, short_terrain):
    proc = cli("run", "--terrain", str(short_terrain), *GAIT, "--repeats", "2", "--seed", "5")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    repeats = [ln for ln in lines if ln.startswith("repeat ")]
    assert len(repeats) == 2
    assert all("timeout" in ln and "cm/s" in ln and "(speed from progress)" in ln for ln in repeats)
    assert "A_K=30 deg" in proc.stdout and "T=2.5 s" in proc.stdout
    assert any(ln.startswith("mean speed") and "±" in ln and "2 repeat(s)" in ln for ln in lines)


@pytest.mark.slow
def test_json_is_one_object_with_stable_fields_and_replays(cli, short_terrain):
    args = ("run", "--terrain", str(short_terrain), *GAIT, "--repeats", "2", "--json")
    first, second = cli(*args), cli(*args)
    assert first.returncode == 0, first.stderr
    data = json.loads(first.stdout)
    assert {"repeats", "mean_speed_cm_s", "sd_speed_cm_s"} <= set(data)
    assert len(data["repeats"]) == 2
    for r in data["repeats"]:
        assert {"outcome", "travel_time_s", "progress_m", "speed_cm_s", "seed"} <= set(r)
        assert r["outcome"] == "timeout" and r["progress_m"] > 0.05
    speeds = [r["speed_cm_s"] for r in data["repeats"]]
    assert data["mean_speed_cm_s"] == pytest.approx(sum(speeds) / 2)
    assert data["repeats"][0]["seed"] != data["repeats"][1]["seed"]
    assert json.loads(second.stdout) == data  # same seed, same numbers


def test_unknown_backend_is_a_usage_error(cli):
    assert_user_error(cli("run", "--backend", "gazebo"), "unknown backend 'gazebo'", "sim")


def test_set_outside_the_terrain_bounds_is_a_usage_error(cli):
    assert_user_error(
        cli("run", "--terrain", "flat-high-friction", "--set", "A_K=5"),
        "--set A_K=5",
        "allowed: [10, 35] deg",
    )


def test_a_joint_map_naming_a_missing_joint_is_a_usage_error(cli, tmp_path):
    urdf = model.write_urdf(tmp_path)
    directions = zip(JOINT_NAMES, ALLI_BOT.servo_direction, strict=True)
    joints = {n: {"urdf": n, "direction": d} for n, d in directions}
    joints["hip_2"]["urdf"] = "front_right_shoulder"
    jmap = tmp_path / "map.yaml"
    jmap.write_text(
        yaml.safe_dump(
            {"joints": joints, "front_marker_link": "torso_front", "rear_marker_link": "torso_rear"}
        )
    )
    proc = cli("run", "-o", f"urdf={urdf}", "-o", f"joint_map={jmap}")
    assert_user_error(proc, "joints.hip_2", "'front_right_shoulder'", "allibot.urdf")


def test_bad_repeats_and_options_are_usage_errors(cli):
    assert_user_error(cli("run", "--repeats", "0"), "--repeats 0", "at least 1")
    assert_user_error(cli("run", "-o", "urdf"), "--option 'urdf'", "KEY=VALUE")


@pytest.mark.slow
def test_ctrl_c_stops_and_exits_130_with_the_repeats_done(tmp_path):
    # Repeat 1 ends fast (timeout 1 s); repeat 2 runs a long course and is interrupted.
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(variant_data("flat-high-friction", course={"timeout_s": 1})))
    proc = subprocess.Popen(
        [str(ALLIBOT), "run", "--terrain", str(path), *GAIT, "--repeats", "400"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    first = proc.stdout.readline()
    assert first.startswith("repeat 1 "), first
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, (out, err)
    assert "mean speed" in out
    assert "Traceback" not in err
    assert "interrupted after" in err and "robot was stopped" in err
