"""Calibration against the virtual camera's ground truth (a distorted camera 2 m above a
2 m x 1.5 m arena)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from allibot_cli.errors import ConfigError, UsageError
from allibot_cli.vision.calibration import FloorCalibration, parse_calibration
from allibot_cli.vision.calibration_fit import (
    CalibrationError,
    check_quality,
    fit_board,
    fit_points,
)
from allibot_cli.vision.chessboard import find_corners, parse_grid
from tests.vision import scenes

SIZE = (scenes.WIDTH, scenes.HEIGHT)


def _floor_errors_mm(cal: FloorCalibration, cam, height_m: float) -> np.ndarray:
    truth = scenes.arena_points(height_m=height_m)
    px = cam.camera.project(truth)
    return np.linalg.norm(cal.pixel_to_floor(px, height_m) - truth[:, :2], axis=1) * 1000


def test_corners_are_found_to_a_tenth_of_a_pixel_in_canonical_order(cam):
    board = scenes.floor_boards()[3]
    corners = find_corners(cam.render(board=board), *scenes.GRID)
    err = np.linalg.norm(corners - cam.camera.project(board.corners_floor()), axis=1)
    assert err.mean() < 0.1 and err.max() < 0.3


def test_floor_positions_recovered_within_2_mm_mean_5_mm_max(calibration, cam):
    err = _floor_errors_mm(calibration, cam, 0.0)
    assert err.mean() <= 2.0, err.mean()
    assert err.max() <= 5.0, err.max()
    assert calibration.method == "board" and calibration.parallax_corrected


def test_raised_markers_recovered_within_5_mm(calibration, cam):
    err = _floor_errors_mm(calibration, cam, scenes.MARKER_HEIGHT_M)
    assert err.max() <= 5.0, err.max()
    # ...whereas ignoring the 5 cm marker height puts the arena's edges centimetres off.
    truth = scenes.arena_points(height_m=scenes.MARKER_HEIGHT_M)
    flat = calibration.pixel_to_floor(cam.camera.project(truth), 0.0)
    assert np.linalg.norm(flat - truth[:, :2], axis=1).max() * 1000 > 15


def test_reported_held_out_errors_are_small_and_honest(calibration):
    assert 0 < calibration.rms_px < 0.3
    assert 0 < calibration.floor_error_mean_mm < 2.0
    assert calibration.floor_error_max_mm >= calibration.floor_error_mean_mm
    assert abs(calibration.camera_height_m - 2.0) < 0.01


def test_homography_on_distorted_pixels_errs_by_centimetres(calibration, cam, floor_views):
    # The naive method: one homography from the floor boards' distorted corner pixels to their
    # (here exactly known) floor positions.
    boards = scenes.floor_boards()
    px = np.vstack([v.corners_px for v in floor_views])
    xy = np.vstack([b.corners_floor()[:, :2] for b in boards])
    h, _ = cv2.findHomography(px, xy)
    truth = scenes.arena_points()
    naive = cv2.perspectiveTransform(cam.camera.project(truth).reshape(-1, 1, 2), h).reshape(-1, 2)
    naive_err = np.linalg.norm(naive - truth[:, :2], axis=1) * 1000
    ours = _floor_errors_mm(calibration, cam, 0.0)
    assert naive_err.max() > 20, naive_err.max()
    assert naive_err.mean() > 4 * ours.mean(), (naive_err.mean(), ours.mean())


def test_floor_only_views_refuse_raised_markers_without_camera_height(floor_views):
    with pytest.raises(CalibrationError, match="--camera-height-mm"):
        fit_board(floor_views, SIZE, *scenes.GRID, scenes.SQUARE_M, marker_height_m=0.05)


def test_floor_only_views_with_camera_height_correct_parallax(floor_views, cam):
    cal = fit_board(
        floor_views,
        SIZE,
        *scenes.GRID,
        scenes.SQUARE_M,
        marker_height_m=0.05,
        camera_height_m=float(cam.camera.centre_m[2]),
    )
    assert cal.method == "board-floor-only" and cal.parallax_corrected
    assert _floor_errors_mm(cal, cam, 0.0).mean() <= 2.0
    assert _floor_errors_mm(cal, cam, 0.05).max() <= 6.0


def test_floor_only_views_map_the_floor_itself(floor_views, cam):
    cal = fit_board(floor_views, SIZE, *scenes.GRID, scenes.SQUARE_M)
    assert not cal.parallax_corrected
    assert any("not corrected" in n for n in cal.notes)
    err = _floor_errors_mm(cal, cam, 0.0)
    assert err.mean() <= 2.0 and err.max() <= 6.0


def test_too_few_views(floor_views):
    with pytest.raises(CalibrationError, match="too few views: the board was found in 2"):
        fit_board(floor_views[:2], SIZE, *scenes.GRID, scenes.SQUARE_M)


def test_grid_parsing_refuses_ambiguous_and_malformed_boards():
    assert parse_grid("9x6") == (9, 6)
    with pytest.raises(UsageError, match="180"):
        parse_grid("7x7")
    with pytest.raises(UsageError, match="COLSxROWS"):
        parse_grid("nine")


def test_quality_threshold_refuses_unless_forced(calibration):
    with pytest.raises(CalibrationError, match=r"refused.*--force"):
        check_quality(calibration, max_rms_px=0.001, max_floor_error_mm=3.0, force=False)
    check_quality(calibration, max_rms_px=0.001, max_floor_error_mm=3.0, force=True)
    check_quality(calibration, max_rms_px=1.0, max_floor_error_mm=3.0, force=False)


def test_yaml_round_trip_keeps_the_mapping(calibration, cam):
    back = parse_calibration(calibration.to_yaml(), "cal.yaml")
    px = cam.camera.project(scenes.arena_points())
    assert np.allclose(back.pixel_to_floor(px), calibration.pixel_to_floor(px), atol=1e-9)


def test_yaml_with_missing_fields_names_them(calibration):
    import yaml

    data = yaml.safe_load(calibration.to_yaml())
    del data["camera_matrix"], data["tvec"]
    with pytest.raises(ConfigError) as exc:
        parse_calibration(yaml.safe_dump(data), "old.yaml")
    msg = str(exc.value)
    assert "old.yaml" in msg and "camera_matrix" in msg and "tvec" in msg


def test_measured_points_with_heights_give_the_full_model(cam):
    rng = np.random.default_rng(3)
    xyz = scenes.arena_points(9, 7)
    xyz[::3, 2] = 0.3  # some points measured on a 30 cm box: pins focal length and pose
    px = cam.camera.project(xyz) + rng.normal(0, 0.1, (len(xyz), 2))
    cal = fit_points(px, xyz, SIZE, marker_height_m=0.05)
    assert cal.parallax_corrected
    assert _floor_errors_mm(cal, cam, 0.0).mean() <= 2.0
    assert _floor_errors_mm(cal, cam, 0.05).max() <= 5.0
    assert cal.floor_error_mean_mm < 2.0


def test_measured_floor_points_need_camera_height_for_raised_markers(cam):
    xyz = scenes.arena_points(9, 7)
    with pytest.raises(CalibrationError, match="--camera-height-mm"):
        fit_points(cam.camera.project(xyz), xyz, SIZE, marker_height_m=0.05)


def test_tilted_views_alone_cannot_fix_the_floor(tilted_views):
    with pytest.raises(CalibrationError, match="lying flat on the floor"):
        fit_board(tilted_views, SIZE, *scenes.GRID, scenes.SQUARE_M)
