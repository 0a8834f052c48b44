"""`allibot calibrate` as a user runs it, on synthesised views of a known camera."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import yaml

from allibot_cli.vision.mjpeg import MjpegServer
from tests.conftest import assert_user_error
from tests.vision import scenes

GRID = ["--grid", "9x6", "--square-mm", "40"]


@pytest.fixture(scope="module")
def cam():
    return scenes.camera()


@pytest.fixture(scope="module")
def view_frames(cam):
    return [cam.render(board=b) for b in scenes.floor_boards() + scenes.tilted_boards()]


@pytest.fixture(scope="module")
def views_dir(tmp_path_factory, view_frames):
    d = tmp_path_factory.mktemp("views")
    for i, frame in enumerate(view_frames):
        cv2.imwrite(str(d / f"view{i:02d}.png"), frame)
    return d


@pytest.mark.slow
def test_calibrate_from_images_stores_exports_and_lists(cli, tmp_path, views_dir, cam):
    proc = cli(
        "calibrate",
        *GRID,
        "--images",
        str(views_dir),
        "--marker-height-mm",
        "50",
        "--export",
        "cal.yaml",
    )
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "board found in 16 of 16 images" in out
    assert "10 views of the board on the floor, 6 tilted" in out
    assert "stored as calibration #1 in allibot.db" in out
    assert "reprojection" in out and "mm mean" in out

    data = yaml.safe_load((tmp_path / "cal.yaml").read_text())
    assert data["method"] == "board" and data["marker_height_m"] == 0.05
    from allibot_cli.vision.calibration import load_calibration_file

    cal = load_calibration_file(tmp_path / "cal.yaml")
    truth = scenes.arena_points(height_m=0.05)
    err = np.linalg.norm(cal.pixel_to_floor(cam.camera.project(truth)) - truth[:, :2], axis=1)
    assert err.max() < 0.005

    listed = cli("calibrate", "--list")
    assert listed.returncode == 0 and listed.stdout.startswith("#1 ")

    imported = cli("calibrate", "--import", "cal.yaml", "--db", "other.db")
    assert imported.returncode == 0, imported.stderr
    assert "stored as calibration #1 in other.db" in imported.stdout


@pytest.mark.slow
def test_calibrate_live_from_the_virtual_camera_stream(cli, view_frames):
    count = [0]

    def provider():
        count[0] += 1
        return view_frames[(count[0] // 3) % len(view_frames)]

    with MjpegServer(provider, fps=30) as server:
        proc = cli(
            "calibrate",
            *GRID,
            "--source",
            server.url,
            "--views",
            "12",
            "--duration",
            "30",
            "--marker-height-mm",
            "50",
        )
    assert proc.returncode == 0, proc.stderr
    assert "view 1/12 accepted" in proc.stdout and "view 12/12 accepted" in proc.stdout
    assert "stored as calibration #1" in proc.stdout


@pytest.mark.slow
def test_no_chessboard_in_any_view(cli, tmp_path, cam):
    d = tmp_path / "empty"
    d.mkdir()
    for i in range(2):
        cv2.imwrite(str(d / f"{i}.png"), cam.render(scenes.robot_markers(np.zeros(2), 0.0)))
    assert_user_error(
        cli("calibrate", *GRID, "--images", str(d)),
        "no 9x6 chessboard found in any view",
        "2 images",
    )


def test_too_few_views(cli, tmp_path, view_frames):
    d = tmp_path / "two"
    d.mkdir()
    for i in range(2):
        cv2.imwrite(str(d / f"{i}.png"), view_frames[i])
    assert_user_error(cli("calibrate", *GRID, "--images", str(d)), "too few views", "at least 3")


def test_floor_views_only_ask_for_the_camera_height(cli, tmp_path, view_frames):
    d = tmp_path / "floor"
    d.mkdir()
    for i in range(4):
        cv2.imwrite(str(d / f"{i}.png"), view_frames[i])
    assert_user_error(
        cli("calibrate", *GRID, "--images", str(d), "--marker-height-mm", "50"),
        "flat on the floor",
        "--camera-height-mm",
    )


def test_unreadable_source(cli, tmp_path):
    assert_user_error(
        cli("calibrate", *GRID, "--source", "missing.mp4"), "missing.mp4", "no such file"
    )
    assert_user_error(
        cli("calibrate", *GRID, "--source", "http://127.0.0.1:9/stream.mjpg"),
        "cannot be opened",
        "http(s)/rtsp URL",
    )


def test_calibration_file_with_missing_fields(cli, tmp_path):
    (tmp_path / "bad.yaml").write_text("method: board\nimage_width_px: 640\n")
    proc = cli("calibrate", "--import", "bad.yaml")
    assert_user_error(proc, "bad.yaml", "image_height_px", "camera_matrix", "Field required")


def test_usage_errors(cli):
    assert_user_error(cli("calibrate", "--square-mm", "40"), "exactly one of --grid")
    assert_user_error(
        cli("calibrate", "--grid", "8x6", "--square-mm", "40", "--images", "."), "180"
    )
    assert_user_error(cli("calibrate", "--grid", "9x6", "--images", "."), "--square-mm")


def test_calibrate_from_measured_points(cli, tmp_path, cam):
    xyz = scenes.arena_points(9, 7)
    xyz[::3, 2] = 0.3  # some points measured on top of a 30 cm box
    px = cam.camera.project(xyz)
    lines = ["u_px,v_px,x_m,y_m,z_m"] + [
        f"{u:.3f},{v:.3f},{x},{y},{z}" for (u, v), (x, y, z) in zip(px, xyz, strict=True)
    ]
    (tmp_path / "pts.csv").write_text("\n".join(lines) + "\n")
    proc = cli(
        "calibrate",
        "--points",
        "pts.csv",
        "--image-size",
        "800x600",
        "--marker-height-mm",
        "50",
        "--export",
        "pts.yaml",
    )
    assert proc.returncode == 0, proc.stderr
    assert "(points, 0 views, 63 points)" in proc.stdout
    from allibot_cli.vision.calibration import load_calibration_file

    cal = load_calibration_file(tmp_path / "pts.yaml")
    truth = scenes.arena_points(height_m=0.05)
    err = np.linalg.norm(cal.pixel_to_floor(cam.camera.project(truth)) - truth[:, :2], axis=1)
    assert err.max() < 0.005

    (tmp_path / "bad.csv").write_text("u,v,x,y\n1,2,3,4\n")
    assert_user_error(
        cli("calibrate", "--points", "bad.csv", "--image-size", "800x600"),
        "bad.csv",
        "missing column(s) u_px, v_px, x_m, y_m",
    )
    assert_user_error(cli("calibrate", "--points", "pts.csv"), "--image-size")


@pytest.mark.slow
def test_a_calibration_worse_than_the_rig_allows_is_refused_unless_forced(
    cli, tmp_path, view_frames
):
    d = tmp_path / "few"
    d.mkdir()
    for i in (0, 1, 2, 3, 10, 11, 12, 13):  # four floor views, four tilted
        cv2.imwrite(str(d / f"{i:02d}.png"), view_frames[i])
    rig = yaml.safe_load((scenes.RIGS_DIR / "default.yaml").read_text())
    rig["calibration"] = {"max_rms_px": 1.0, "max_floor_error_mm": 0.01}
    (tmp_path / "strict.yaml").write_text(yaml.safe_dump(rig))
    args = ["calibrate", *GRID, "--images", str(d), "--rig", "strict.yaml"]
    assert_user_error(cli(*args), "calibration refused", "> 0.01 mm", "--force")
    assert not (tmp_path / "allibot.db").exists() or "#" not in cli("calibrate", "--list").stdout
    forced = cli(*args, "--force")
    assert forced.returncode == 0, forced.stderr
    assert "stored as calibration #1" in forced.stdout
