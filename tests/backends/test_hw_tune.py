"""Unattended, as a lab would run it but with no robot: `allibot emulate`, then `allibot
calibrate` against its chessboard, then `allibot tune --backend hw`, then `allibot report` —
every one a real process; bytes over the emulator's pty, frames over its HTTP stream."""

from __future__ import annotations

import signal
import subprocess
import time

import pytest

from tests.conftest import ALLIBOT, assert_user_error, run_allibot
from tests.emulator.rig import (
    get_json,
    marker_errors_m,
    post,
    short_course,
    start_emulate_cli,
    wait_until,
)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    d = tmp_path_factory.mktemp("hwtune")
    course = short_course(d)
    proc, info = start_emulate_cli(["--terrain", str(course), "--board", "--seed", "1"], d)
    base = info["camera"].removesuffix("/stream.mjpg")
    info["base"] = base
    info["port"] = base.rsplit(":", 1)[1]
    info["marker_mm"] = info["calibrate"].split("--marker-height-mm ")[1].rstrip(")")
    yield d, course, info
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=20)


@pytest.fixture(scope="module")
def calibrated(rig):
    d, _course, info = rig
    cal = run_allibot(
        "calibrate",
        *("--grid", "9x6", "--square-mm", "50", "--source", info["camera"]),
        *("--views", "10", "--duration", "40", "--marker-height-mm", info["marker_mm"]),
        cwd=d,
    )
    assert cal.returncode == 0, cal.stdout + cal.stderr
    assert "stored as calibration #1" in cal.stdout
    post(info["base"], "/board/off")
    return rig


def hw_args(info: dict, course) -> list[str]:
    reset = f"{ALLIBOT} emulate-reset --port {info['port']}"
    return [
        *("--terrain", str(course), "--backend", "hw", "--serial", info["serial"]),
        *("--source", info["camera"], "--operator", f"command:{reset}"),
    ]


def test_calibrate_then_tune_on_the_emulator_stores_runs_that_match_ground_truth(calibrated):
    d, course, info = calibrated
    began = time.monotonic()
    tune = run_allibot(
        "tune",
        *hw_args(info, course),
        *("--budget", "2", "--seed-points", "1", "--repeats", "1"),
        cwd=d,
        timeout=240,
    )
    assert tune.returncode == 0, tune.stdout + tune.stderr

    from allibot_cli.store import open_store, runs_of_study

    with open_store(f"sqlite:///{d / 'allibot.db'}") as store, store.session() as session:
        runs = [
            (r.outcome, r.speed_cm_s, r.calibration_id, r.backend, dict(r.recording))
            for r in runs_of_study(session, "hw-short-hw")
        ]
    assert len(runs) == 2
    truth = get_json(info["base"], f"/truth?since={began}")["frames"]
    walks = get_json(info["base"], "/status")["walks"]
    for outcome, speed, calibration_id, backend, rec in runs:
        assert backend == "hw" and outcome == "reached"
        assert calibration_id == 1 and rec["calibration_id"] == 1
        assert rec["frames"]["t_s"] and rec["commands"]["seq"] and rec["stops"]["seq"]
        # Every frame within 1 cm of where the robot really was in it.
        errors = marker_errors_m(rec, truth)
        assert len(errors) > 0.9 * len(rec["frames"]["t_s"]), (
            len(errors),
            len(rec["frames"]["t_s"]),
        )
        assert errors.max() < 0.01, errors.max()
        # The robot's own record of the same walk: it started once the commands came.
        t0 = rec["t0_monotonic_s"]
        walk = next(w for w in walks if t0 <= w["start_s"] <= t0 + 0.5)
        assert walk["ended_by"] != "watchdog", "the host stalled for 0.5 s: machine overloaded?"
        assert walk["ended_by"] == "stop" and walk["speed_cm_s"] is not None
        assert speed == pytest.approx(walk["speed_cm_s"], rel=0.05)

    report = run_allibot("report", cwd=d)
    assert report.returncode == 0, report.stderr
    assert "hw-short" in report.stdout and "hw" in report.stdout


def test_ctrl_c_during_a_repeat_stops_the_robot(calibrated):
    d, course, info = calibrated
    proc = subprocess.Popen(
        [
            *(str(ALLIBOT), "tune", *hw_args(info, course), "--study", "hw-ctrl-c"),
            *("--budget", "1", "--seed-points", "1"),
        ],
        cwd=d,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        walking = wait_until(
            lambda: (
                proc.poll() is not None or get_json(info["base"], "/status")["mode"] == "active"
            ),
            timeout_s=60,
        )
        walking = walking and proc.poll() is None
        assert walking, proc.stderr.read() if proc.poll() is not None else "never walked"
        time.sleep(0.5)
        sent_at = time.monotonic()
        proc.send_signal(signal.SIGINT)
        _out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    status = get_json(info["base"], "/status")
    assert status["mode"] == "stopped"
    stops = [e for e in status["events"] if e["kind"] == "stop" and e["time_s"] >= sent_at]
    assert stops, status["events"][-5:]
    assert stops[0]["time_s"] - sent_at < 1.0

    from allibot_cli.store import open_store, runs_of_study

    with open_store(f"sqlite:///{d / 'allibot.db'}") as store, store.session() as session:
        outcomes = [r.outcome for r in runs_of_study(session, "hw-ctrl-c")]
    assert outcomes == ["aborted"]


def test_hw_options_are_checked_before_anything_runs(cli, tmp_path):
    assert_user_error(cli("tune", "--backend", "hw"), "--backend hw needs --serial")
    assert_user_error(cli("tune", "--serial", "/dev/null"), "--serial applies to --backend hw")
    assert_user_error(
        cli("tune", "--backend", "hw", "--serial", "x", "--operator", "robot"),
        "--operator 'robot'",
        "prompt, auto or command:CMD",
    )
    assert_user_error(
        cli("tune", "--backend", "hw", "--serial", "x", "--calibration", "none.yaml"),
        "calibration file none.yaml does not exist",
    )


def test_prompting_the_operator_needs_a_terminal(cli, tmp_path):
    from allibot_cli.vision.virtual_camera import overhead_camera
    from tests.emulator.rig import truth_calibration

    cal = tmp_path / "cal.yaml"
    cal.write_text(truth_calibration(overhead_camera(), 0.086).to_yaml(), encoding="utf-8")
    assert_user_error(
        cli("tune", "--backend", "hw", "--serial", "x", "--calibration", str(cal)),
        "--operator prompt asks on the terminal",
        "--operator auto",
    )
