"""Find a chessboard's inner corners in a frame, to sub-pixel accuracy, in a canonical order.

OpenCV returns the corners of a board in an order that depends on the view (mirrored or
rotated by 180° from one frame to the next). The calibration takes the floor frame from the
board, so every view is put into one order here: the board's own frame faces the camera, and
the square diagonally outside the first corner is black (as on OpenCV's printed pattern). That
is only decidable for a board whose inner-corner counts differ in parity (e.g. 9x6).
"""

from __future__ import annotations

import cv2
import numpy as np

from allibot_cli.errors import UsageError

SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 60, 1e-4)


def parse_grid(text: str) -> tuple[int, int]:
    """``"9x6"`` -> ``(9, 6)`` inner corners; refuses boards that look the same rotated."""
    parts = text.lower().split("x")
    try:
        cols, rows = (int(p) for p in parts)
    except ValueError:
        raise UsageError(
            f"--grid {text!r}: expected COLSxROWS inner corners, for example 9x6"
        ) from None
    if cols < 3 or rows < 3:
        raise UsageError(f"--grid {text}: a board needs at least 3x3 inner corners")
    if cols % 2 == rows % 2:
        raise UsageError(
            f"--grid {text}: a board with {cols}x{rows} inner corners looks the same turned by "
            "180°, so its orientation on the floor is ambiguous; use counts of different parity, "
            "for example 9x6"
        )
    return cols, rows


def board_points(cols: int, rows: int, square_m: float) -> np.ndarray:
    """Inner corners (N, 3) in the board's frame, row by row."""
    j, i = np.mgrid[0:rows, 0:cols]
    return np.column_stack([i.ravel(), j.ravel(), np.zeros(i.size)]).astype(float) * square_m


def _patch_mean(gray: np.ndarray, xy: np.ndarray) -> float:
    h, w = gray.shape
    x, y = round(xy[0]), round(xy[1])
    patch = gray[max(y - 1, 0) : min(y + 2, h), max(x - 1, 0) : min(x + 2, w)]
    return float(patch.mean()) if patch.size else 255.0


def canonical_order(corners: np.ndarray, cols: int, rows: int, gray: np.ndarray) -> np.ndarray:
    """Reorder detected corners (N, 2) so the board frame faces the camera and corner 0 has the
    black outer square (see the module docstring)."""
    grid = corners.reshape(rows, cols, 2).copy()
    a = grid[0, 1] - grid[0, 0]
    b = grid[1, 0] - grid[0, 0]
    # Image axes are x right, y down, z into the scene: a board facing the camera has its
    # z = x × y pointing back at the lens, i.e. a negative image-plane cross product.
    if a[0] * b[1] - a[1] * b[0] > 0:
        grid = grid[:, ::-1]
    first = grid[0, 0] + 0.5 * (grid[0, 0] - grid[1, 1])
    last = grid[-1, -1] + 0.5 * (grid[-1, -1] - grid[-2, -2])
    if _patch_mean(gray, first) > _patch_mean(gray, last):
        grid = grid[::-1, ::-1]
    return grid.reshape(-1, 2)


def find_corners(image: np.ndarray, cols: int, rows: int, fast: bool = False) -> np.ndarray | None:
    """The board's inner corners (N, 2) px in canonical order, or ``None`` if not found.

    ``fast`` skips the slower sector-based detector tried when the classic one fails (for
    live capture, where the next frame is another chance).
    """
    gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    # CALIB_CB_FAST_CHECK is not used: it misses small, distant boards that the full check finds
    # in about the same time.
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    found, corners = cv2.findChessboardCorners(gray, (cols, rows), flags=flags)
    if found:
        # The refinement window must stay inside the four squares around a corner.
        pts = corners.reshape(rows, cols, 2)
        square_px = float(np.linalg.norm(np.diff(pts, axis=1), axis=2).min())
        half = int(np.clip(0.4 * square_px, 2, 7))
        corners = cv2.cornerSubPix(gray, corners, (half, half), (-1, -1), SUBPIX_CRITERIA)
    elif not fast:
        found, corners = cv2.findChessboardCornersSB(
            gray, (cols, rows), flags=cv2.CALIB_CB_ACCURACY
        )
    if not found:
        return None
    return canonical_order(corners.reshape(-1, 2).astype(float), cols, rows, gray)
