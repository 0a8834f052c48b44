"""`allibot track` as a user runs it: reading the virtual camera's HTTP stream and recordings."""

from __future__ import annotations

import csv
import math

import cv2
import numpy as np
import pytest

from allibot_cli.vision.mjpeg import MjpegServer
from tests.conftest import assert_user_error
from tests.vision import scenes

N_POSES = 30


@pytest.fixture(scope="module")
def cam():
    return scenes.camera()


@pytest.fixture(scope="module")
def path_frames(cam):
    poses = [scenes.robot_pose(k, N_POSES) for k in range(N_POSES)]
    return poses, [cam.render(scenes.robot_markers(c, h)) for c, h in poses]


@pytest.fixture
def cal_file(tmp_path, cam):
    path = tmp_path / "truth.yaml"
    path.write_text(scenes.truth_calibration(cam).to_yaml())
    return path


def test_track_reads_the_virtual_camera_http_stream(cli, tmp_path, cal_file, path_frames):
    poses, frames = path_frames
    count = [0]

    def provider():
        count[0] += 1
        return frames[count[0] % len(frames)]

    with MjpegServer(provider, fps=30) as server:
        proc = cli(
            "track",
            "--source",
            server.url,
            "--calibration",
            str(cal_file),
            "--frames",
            "40",
            "--csv",
            "run.csv",
            "--show",
            "run.mp4",
        )
    assert proc.returncode == 0, proc.stderr
    assert "40 frames over" in proc.stdout and "robot seen in 100.0%" in proc.stdout
    assert "goal marker in 100.0%" in proc.stdout

    with open(tmp_path / "run.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 40
    truth = np.array([c for c, _ in poses])
    for row in rows:
        c = np.array([float(row["centroid_x_m"]), float(row["centroid_y_m"])])
        k = int(np.argmin(np.linalg.norm(truth - c, axis=1)))
        assert np.linalg.norm(truth[k] - c) < 0.004  # JPEG-compressed stream
        heading = math.radians(float(row["heading_deg"]))
        assert abs((heading - poses[k][1] + math.pi) % (2 * math.pi) - math.pi) < math.radians(2)
        assert abs(float(row["goal_x_m"]) - 1.0) < 0.005 and row["goal_seen"] == "1"

    video = cv2.VideoCapture(str(tmp_path / "run.mp4"))
    n = 0
    while video.read()[0]:
        n += 1
    assert n == 40


def test_track_prints_each_frame_of_a_recording(cli, tmp_path, cal_file, path_frames):
    for i, frame in enumerate(path_frames[1][:3]):
        cv2.imwrite(str(tmp_path / f"f{i}.png"), frame)
    proc = cli("track", "--source", str(tmp_path), "--calibration", str(cal_file))
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("t=")]
    assert len(lines) == 3 and "heading" in lines[0] and "centroid" in lines[0]
    assert "3 frames over" in proc.stdout


@pytest.mark.slow
def test_track_uses_the_newest_stored_calibration_and_refuses_unknown_ids(
    cli, tmp_path, cal_file, path_frames
):
    for _ in range(2):
        imported = cli("calibrate", "--import", str(cal_file))
        assert imported.returncode == 0, imported.stderr
    cv2.imwrite(str(tmp_path / "one.png"), path_frames[1][0])
    proc = cli("track", "--source", "one.png")
    assert proc.returncode == 0, proc.stderr
    assert "with calibration #2" in proc.stdout
    assert_user_error(
        cli("track", "--source", "x.mp4", "--calibration", "7"),
        "--calibration 7",
        "stored ids: 1, 2",
    )


def test_track_without_any_calibration(cli):
    assert_user_error(cli("track", "--source", "0"), "no calibration", "allibot calibrate")


def test_track_unreadable_source(cli, cal_file):
    assert_user_error(
        cli("track", "--source", "nothing.avi", "--calibration", str(cal_file)),
        "nothing.avi",
        "no such file",
    )
    assert_user_error(
        cli("track", "--source", "http://127.0.0.1:9/stream.mjpg", "--calibration", str(cal_file)),
        "cannot be opened",
    )


def test_track_refuses_frames_of_another_resolution(cli, tmp_path, cal_file):
    cv2.imwrite(str(tmp_path / "small.png"), np.zeros((240, 320, 3), np.uint8))
    assert_user_error(
        cli("track", "--source", str(tmp_path / "small.png"), "--calibration", str(cal_file)),
        "320x240",
        "800x600",
    )
