"""Fit a :class:`FloorCalibration` from chessboard views or from measured pixel <-> floor points.

Board views fall in two kinds, told apart by the plane each board lies in: views of the board
flat on the floor (they all share one plane) and views of it held at varied tilts. The tilted
views pin the focal length; with them the lens model comes from all views, and the floor's pose
from a plane fitted through every floor-view corner. Views of a board flat on the floor alone
do not pin the focal length (the floor is nearly parallel to the image, so focal length and
distance trade off) — enough to map the floor itself, not enough to correct the parallax of
raised markers. Then the camera height (``camera_height_m``) fixes the focal length, or, when
the markers are on the floor, the parallax does not matter.

Quality is measured on held-out data: the fit is repeated on half of each view's corners (a
checkerboard pattern of them) and judged on the other half, both in pixels and in floor mm.
The stored model is then fitted on all corners.

The floor frame comes from the first view of the board on the floor: origin at its first inner
corner (shifted by ``board_origin_xy``), x along its first row, z up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from allibot_cli.errors import UsageError
from allibot_cli.vision.calibration import FloorCalibration
from allibot_cli.vision.chessboard import board_points
from allibot_cli.vision.pinhole import PinholeCamera

MIN_VIEWS = 3
MIN_TILTED_VIEWS = 2
MIN_FLOOR_VIEWS = 2
MIN_POINTS = 12
NOMINAL_HFOV_DEG = 60.0
_CALIB_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 300, 1e-12)
_FIXED_FOCAL = (
    cv2.CALIB_USE_INTRINSIC_GUESS
    | cv2.CALIB_FIX_FOCAL_LENGTH
    | cv2.CALIB_FIX_PRINCIPAL_POINT
    | cv2.CALIB_FIX_ASPECT_RATIO
    | cv2.CALIB_FIX_K3
)


class CalibrationError(UsageError):
    """The views or points cannot give a calibration (too few, degenerate, inconsistent)."""


@dataclass(frozen=True)
class BoardView:
    """The canonical-order corners (N, 2) px of one view, and where it came from."""

    name: str
    corners_px: np.ndarray


@dataclass
class _Solution:
    camera: PinholeCamera
    view_poses: dict[int, tuple[np.ndarray, np.ndarray]]  # view index -> board rvec, tvec
    fit_rms_px: float


def _nominal_matrix(size: tuple[int, int], f: float | None = None) -> np.ndarray:
    w, h = size
    f = f or (w / 2) / math.tan(math.radians(NOMINAL_HFOV_DEG) / 2)
    return np.array([[f, 0, (w - 1) / 2], [0, f, (h - 1) / 2], [0, 0, 1]], float)


def _calibrate(obj, img, size, flags, k0=None):
    obj = [np.asarray(o, np.float32).reshape(-1, 1, 3) for o in obj]
    img = [np.asarray(p, np.float32).reshape(-1, 1, 2) for p in img]
    k0 = None if k0 is None else k0.copy()
    rms, k, d, rvecs, tvecs = cv2.calibrateCamera(
        obj, img, size, k0, np.zeros(5), flags=flags, criteria=_CALIB_CRITERIA
    )
    return rms, k, d.ravel()[:5], [r.ravel() for r in rvecs], [t.ravel() for t in tvecs]


def _plane(rvec: np.ndarray, tvec: np.ndarray) -> tuple[np.ndarray, float]:
    """A view's board plane in the camera frame: unit normal pointing away from the camera and
    distance from the lens centre."""
    n = cv2.Rodrigues(rvec)[0][:, 2]
    d = float(n @ tvec)
    return (n, d) if d > 0 else (-n, -d)


def floor_views(rvecs: list[np.ndarray], tvecs: list[np.ndarray]) -> list[int]:
    """Indices of the views whose boards share the plane most views lie in (the floor)."""
    planes = [_plane(r, t) for r, t in zip(rvecs, tvecs, strict=True)]
    best: list[int] = []
    for ni, di in planes:
        group = [
            j
            for j, (nj, dj) in enumerate(planes)
            if np.degrees(np.arccos(np.clip(ni @ nj, -1, 1))) < 4.0 and abs(dj - di) < 0.03 * di
        ]
        if len(group) > len(best):
            best = group
    return best


def _floor_pose(
    board: np.ndarray,
    rvecs: list[np.ndarray],
    tvecs: list[np.ndarray],
    floor: list[int],
    origin_xy: tuple[float, float],
) -> tuple[np.ndarray, np.ndarray]:
    """Floor -> camera (rvec, tvec) from a plane through every floor-view corner."""
    pts = np.vstack([board @ cv2.Rodrigues(rvecs[i])[0].T + tvecs[i] for i in floor])
    centroid = pts.mean(axis=0)
    normal = np.linalg.svd(pts - centroid)[2][2]
    if normal @ (-centroid) < 0:  # z up: from the floor towards the camera
        normal = -normal
    ref_rot = cv2.Rodrigues(rvecs[floor[0]])[0]
    x = ref_rot[:, 0] - (ref_rot[:, 0] @ normal) * normal
    x /= np.linalg.norm(x)
    y = np.cross(normal, x)
    corner0 = tvecs[floor[0]] - ((tvecs[floor[0]] - centroid) @ normal) * normal
    origin = corner0 - origin_xy[0] * x - origin_xy[1] * y
    rot = np.column_stack([x, y, normal])
    return cv2.Rodrigues(rot)[0].ravel(), origin


def _solve_board(
    objs: list[np.ndarray],
    imgs: list[np.ndarray],
    size: tuple[int, int],
    floor: list[int],
    tilted_ok: bool,
    camera_height_m: float | None,
    origin_xy: tuple[float, float],
) -> _Solution:
    board = np.asarray(objs[floor[0]], float)
    if tilted_ok:
        rms, k, d, rvecs, tvecs = _calibrate(objs, imgs, size, cv2.CALIB_FIX_K3)
        rvec, tvec = _floor_pose(board, rvecs, tvecs, floor, origin_xy)
        poses = dict(enumerate(zip(rvecs, tvecs, strict=True)))
        return _Solution(PinholeCamera(k, d, rvec, tvec, size), poses, rms)
    # Floor views only: fix the focal length, either nominally or so that the fitted camera sits
    # camera_height_m above the floor (height scales with focal length).
    fobj = [objs[i] for i in floor]
    fimg = [imgs[i] for i in floor]
    k0 = _nominal_matrix(size)
    for _ in range(8 if camera_height_m else 1):
        rms, k, d, rvecs, tvecs = _calibrate(fobj, fimg, size, _FIXED_FOCAL, k0)
        rvec, tvec = _floor_pose(board, rvecs, tvecs, list(range(len(floor))), origin_xy)
        cam = PinholeCamera(k, d, rvec, tvec, size)
        if not camera_height_m:
            break
        ratio = camera_height_m / cam.centre_m[2]
        if abs(ratio - 1) < 1e-7:
            break
        k0 = _nominal_matrix(size, k[0, 0] * ratio)
    poses = {i: (rvecs[slot], tvecs[slot]) for slot, i in enumerate(floor)}
    return _Solution(cam, poses, rms)


def _rigid_2d(src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation and translation that best map ``src`` onto ``dst`` (Kabsch, no scale)."""
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    u, _, vt = np.linalg.svd((src - cs).T @ (dst - cd))
    rot = (u @ vt).T
    if np.linalg.det(rot) < 0:
        vt[-1] *= -1
        rot = (u @ vt).T
    return rot, cd - rot @ cs


def _held_out_errors(
    cam: PinholeCamera, views_obj, views_img, poses, floor, held, train
) -> tuple[float, np.ndarray]:
    """Reprojection residuals (px) of held-out corners and floor residuals (m) of held-out
    floor-view corners, against the in-plane pose fitted to the training corners."""
    px_err: list[np.ndarray] = []
    floor_err: list[np.ndarray] = []
    for i, (rvec, tvec) in poses.items():
        obj, img = views_obj[i], views_img[i]
        proj, _ = cv2.projectPoints(obj[held], rvec, tvec, cam.camera_matrix, cam.dist_coeffs)
        px_err.append(np.linalg.norm(proj.reshape(-1, 2) - img[held], axis=1))
        if i in floor:
            train_xy = cam.pixel_to_floor(img[train], 0.0)
            rot, shift = _rigid_2d(obj[train][:, :2], train_xy)
            predicted = obj[held][:, :2] @ rot.T + shift
            floor_err.append(np.linalg.norm(cam.pixel_to_floor(img[held], 0.0) - predicted, axis=1))
    px = np.concatenate(px_err)
    return float(np.sqrt(np.mean(px**2))), np.concatenate(floor_err)


def fit_board(
    views: list[BoardView],
    image_size: tuple[int, int],
    cols: int,
    rows: int,
    square_m: float,
    *,
    marker_height_m: float = 0.0,
    camera_height_m: float | None = None,
    board_origin_xy: tuple[float, float] = (0.0, 0.0),
) -> FloorCalibration:
    """A calibration from chessboard views (see the module docstring)."""
    if len(views) < MIN_VIEWS:
        raise CalibrationError(
            f"too few views: the board was found in {len(views)}, at least {MIN_VIEWS} are needed "
            "(move the board around the floor, and hold it at varied tilts)"
        )
    obj = board_points(cols, rows, square_m)
    objs = [obj] * len(views)
    imgs = [v.corners_px for v in views]
    _, _, _, rvecs, tvecs = _calibrate(objs, imgs, image_size, cv2.CALIB_FIX_K3)
    floor = floor_views(rvecs, tvecs)
    if len(floor) < MIN_FLOOR_VIEWS:
        raise CalibrationError(
            f"no views share a plane: at least {MIN_FLOOR_VIEWS} views must show the board lying "
            "flat on the floor (in different places) to fix the floor's pose"
        )
    tilted = len(views) - len(floor)
    notes = [f"{len(floor)} views of the board on the floor, {tilted} tilted"]
    tilted_ok = tilted >= MIN_TILTED_VIEWS
    if not tilted_ok:
        if marker_height_m > 0 and not camera_height_m:
            raise CalibrationError(
                f"only {tilted} of {len(views)} views show the board tilted: views of a board "
                "flat on the floor do not pin the focal length and camera pose needed to correct "
                f"the parallax of markers {marker_height_m * 1000:g} mm above the floor; add views "
                f"of the board held at varied tilts (at least {MIN_TILTED_VIEWS}) or give "
                "--camera-height-mm (the lens centre's height above the floor)"
            )
        if len(floor) < MIN_VIEWS:
            raise CalibrationError(
                f"too few views: {len(floor)} of the board on the floor, "
                f"at least {MIN_VIEWS} are needed"
            )
        notes.append(
            "focal length from the given camera height"
            if camera_height_m
            else "floor views only: parallax of raised markers is not corrected"
        )

    parity = (np.add.outer(np.arange(rows), np.arange(cols)) % 2).ravel()
    train, held = parity == 0, parity == 1
    half = _solve_board(
        [o[train] for o in objs],
        [p[train] for p in imgs],
        image_size,
        floor,
        tilted_ok,
        camera_height_m,
        board_origin_xy,
    )
    rms_px, floor_err = _held_out_errors(
        half.camera, objs, imgs, half.view_poses, floor, held, train
    )
    full = _solve_board(objs, imgs, image_size, floor, tilted_ok, camera_height_m, board_origin_xy)
    cam = full.camera
    return FloorCalibration(
        method="board" if tilted_ok else "board-floor-only",
        image_width_px=image_size[0],
        image_height_px=image_size[1],
        camera_matrix=cam.camera_matrix.tolist(),
        dist_coeffs=cam.dist_coeffs.tolist(),
        rvec=cam.rvec.tolist(),
        tvec=cam.tvec.tolist(),
        marker_height_m=marker_height_m,
        parallax_corrected=tilted_ok or bool(camera_height_m),
        rms_px=rms_px,
        fit_rms_px=full.fit_rms_px,
        floor_error_mean_mm=float(floor_err.mean() * 1000),
        floor_error_max_mm=float(floor_err.max() * 1000),
        views=len(views),
        points=len(views) * cols * rows,
        grid=f"{cols}x{rows}",
        square_mm=square_m * 1000,
        notes=notes,
    )


def _solve_points(px, xyz, size, camera_height_m):
    planar = float(np.ptp(xyz[:, 2])) < 0.01
    flags = (
        cv2.CALIB_USE_INTRINSIC_GUESS
        | cv2.CALIB_FIX_PRINCIPAL_POINT
        | cv2.CALIB_FIX_ASPECT_RATIO
        | cv2.CALIB_FIX_K3
        | cv2.CALIB_ZERO_TANGENT_DIST
    )
    if planar:
        flags |= cv2.CALIB_FIX_FOCAL_LENGTH
    k0 = _nominal_matrix(size)
    for _ in range(8 if planar and camera_height_m else 1):
        rms, k, d, rvecs, tvecs = _calibrate([xyz], [px], size, flags, k0)
        cam = PinholeCamera(k, d, rvecs[0], tvecs[0], size)
        if not (planar and camera_height_m):
            break
        k0 = _nominal_matrix(size, k[0, 0] * camera_height_m / cam.centre_m[2])
    return cam, rms, planar


def fit_points(
    points_px: np.ndarray,
    points_floor: np.ndarray,
    image_size: tuple[int, int],
    *,
    marker_height_m: float = 0.0,
    camera_height_m: float | None = None,
) -> FloorCalibration:
    """A calibration from measured pairs: pixels (N, 2) <-> floor points (N, 3) m (z may be 0)."""
    px = np.asarray(points_px, float).reshape(-1, 2)
    xyz = np.asarray(points_floor, float).reshape(-1, 3)
    if len(px) < MIN_POINTS:
        raise CalibrationError(f"too few points: {len(px)} given, at least {MIN_POINTS} are needed")
    planar = float(np.ptp(xyz[:, 2])) < 0.01
    if planar and marker_height_m > 0 and not camera_height_m:
        raise CalibrationError(
            "all points lie on the floor, which does not pin the focal length and camera pose "
            f"needed to correct the parallax of markers {marker_height_m * 1000:g} mm up; give "
            "--camera-height-mm or points at known heights (a z_m column)"
        )
    idx = np.arange(len(px))
    train, held = idx % 2 == 0, idx % 2 == 1
    half, _, _ = _solve_points(px[train], xyz[train], image_size, camera_height_m)
    px_err = np.linalg.norm(half.project(xyz[held]) - px[held], axis=1)
    floor_err = np.linalg.norm(half.pixel_to_floor(px[held], xyz[held, 2]) - xyz[held, :2], axis=1)
    cam, rms, _ = _solve_points(px, xyz, image_size, camera_height_m)
    corrected = not planar or bool(camera_height_m)
    return FloorCalibration(
        method="points",
        image_width_px=image_size[0],
        image_height_px=image_size[1],
        camera_matrix=cam.camera_matrix.tolist(),
        dist_coeffs=cam.dist_coeffs.tolist(),
        rvec=cam.rvec.tolist(),
        tvec=cam.tvec.tolist(),
        marker_height_m=marker_height_m,
        parallax_corrected=corrected,
        rms_px=float(np.sqrt(np.mean(px_err**2))),
        fit_rms_px=float(rms),
        floor_error_mean_mm=float(floor_err.mean() * 1000),
        floor_error_max_mm=float(floor_err.max() * 1000),
        views=0,
        points=len(px),
        notes=[] if corrected else ["points on the floor only: parallax is not corrected"],
    )


def check_quality(
    cal: FloorCalibration, max_rms_px: float, max_floor_error_mm: float, force: bool
) -> None:
    """Refuse a calibration worse than the thresholds, unless ``force``."""
    problems = []
    if cal.rms_px > max_rms_px:
        problems.append(f"reprojection {cal.rms_px:.3f} px RMS > {max_rms_px:g} px")
    if cal.floor_error_mean_mm > max_floor_error_mm:
        problems.append(f"floor error {cal.floor_error_mean_mm:.2f} mm > {max_floor_error_mm:g} mm")
    if problems and not force:
        raise CalibrationError(
            "calibration refused: "
            + "; ".join(problems)
            + " (held out); take sharper views covering the whole floor, or pass --force"
        )
