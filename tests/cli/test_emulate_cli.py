"""`allibot emulate` and `allibot emulate-reset` as a user runs them."""

from __future__ import annotations

import signal
import urllib.error
import urllib.request

import pytest

from allibot_cli.link.serial_link import SerialLink
from tests.conftest import assert_user_error
from tests.emulator.rig import get_json, post, start_emulate_cli


@pytest.mark.slow
def test_emulate_prints_its_pty_and_camera_answers_and_cleans_up_on_ctrl_c(tmp_path, cli):
    link_path = tmp_path / "robot.tty"
    proc, info = start_emulate_cli(
        ["--terrain", "flat-high-friction", "--serial", str(link_path), "--baud", "115200"],
        tmp_path,
    )
    try:
        assert info["serial"] == str(link_path) and link_path.is_symlink()
        assert info["camera"].startswith("http://127.0.0.1:") and info["camera"].endswith(
            "/stream.mjpg"
        )
        base = info["camera"].removesuffix("/stream.mjpg")
        port = int(base.rsplit(":", 1)[1])
        with urllib.request.urlopen(base + "/frame.jpg", timeout=10) as r:
            assert r.headers["Content-Type"] == "image/jpeg" and len(r.read()) > 1000
        with SerialLink(str(link_path), baud=115200) as link:
            assert link.hello().robot_name == "Alli-bot"
            link.send_stop()
        status = get_json(base, "/status")
        assert status["mode"] == "stopped" and status["marker_height_m"] > 0
        reset = cli("emulate-reset", "--port", str(port))
        assert reset.returncode == 0 and "reset to the start" in reset.stdout
        assert post(base, "/board/on")["ok"]
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
    out = "".join(proc.log_lines)
    assert "robot:" in out and "hello" in out and "stop" in out  # the robot's log
    assert "pty and port released" in err
    assert not link_path.exists()
    with pytest.raises((urllib.error.URLError, OSError)):
        urllib.request.urlopen(base + "/status", timeout=2)


def test_bad_faults_and_sizes_are_usage_errors(cli):
    assert_user_error(cli("emulate", "--faults", "lose=0.1"), "unknown fault 'lose'")
    assert_user_error(cli("emulate", "--camera-size", "big"), "--camera-size 'big'")
    assert_user_error(cli("emulate", "--terrain", "moon"), "moon")


def test_emulate_reset_without_an_emulator_says_so(cli):
    free = _free_port()
    assert_user_error(cli("emulate-reset", "--port", str(free)), f"--port {free}", "no allibot")


def test_serial_path_that_is_a_real_file_is_refused(cli, tmp_path):
    (tmp_path / "taken").write_text("x")
    assert_user_error(cli("emulate", "--serial", "taken"), "--serial taken", "not a symlink")


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
