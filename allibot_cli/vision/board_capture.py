"""Collect chessboard views for a calibration: every image of a folder, or views picked from a
live stream while the board is moved (a view counts only when the board has moved since the
views already taken, so a board left lying still does not fill the set with one pose)."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from allibot_cli.vision.calibration_fit import BoardView, CalibrationError
from allibot_cli.vision.chessboard import find_corners
from allibot_cli.vision.source import RecordedFrames, SourceError


@dataclass
class CollectedViews:
    views: list[BoardView] = field(default_factory=list)
    image_size: tuple[int, int] | None = None
    frames_seen: int = 0
    without_board: list[str] = field(default_factory=list)


def _check_size(got: CollectedViews, frame: np.ndarray, name: str) -> None:
    size = (frame.shape[1], frame.shape[0])
    if got.image_size is None:
        got.image_size = size
    elif size != got.image_size:
        raise SourceError(
            f"{name}: {size[0]}x{size[1]} px, but the first view was "
            f"{got.image_size[0]}x{got.image_size[1]}; all views must come from one camera setting"
        )


def _no_board(cols: int, rows: int, where: str) -> CalibrationError:
    return CalibrationError(
        f"no {cols}x{rows} chessboard found in any view {where}; --grid counts inner corners "
        f"(a board of {cols + 1}x{rows + 1} squares), and the whole board must be in view"
    )


def views_from_images(directory: Path, cols: int, rows: int) -> CollectedViews:
    """A view from every image in ``directory`` that shows the board (images in name order)."""
    if not directory.is_dir():
        raise SourceError(f"--images {directory}: not a folder of images")
    frames = RecordedFrames(str(directory))
    got = CollectedViews()
    for name, (frame, _) in zip(frames.names, frames, strict=True):
        got.frames_seen += 1
        _check_size(got, frame, name)
        corners = find_corners(frame, cols, rows)
        if corners is None:
            got.without_board.append(name)
        else:
            got.views.append(BoardView(name, corners))
    if not got.views:
        raise _no_board(cols, rows, f"of the {got.frames_seen} images in {directory}")
    return got


def views_from_stream(
    frames: Iterable[tuple[np.ndarray, float]],
    cols: int,
    rows: int,
    want: int,
    duration_s: float,
    on_view: Callable[[int, float], None] | None = None,
    min_shift: float = 0.05,
) -> CollectedViews:
    """Up to ``want`` views from a stream, within ``duration_s`` of stream time; a view is taken
    when the board's corners moved by ``min_shift`` of the image width from every view taken."""
    got = CollectedViews()
    for frame, t in frames:
        got.frames_seen += 1
        _check_size(got, frame, f"frame {got.frames_seen}")
        corners = find_corners(frame, cols, rows, fast=True)
        if corners is not None:
            shift = min_shift * frame.shape[1]
            moved = all(
                np.linalg.norm(corners - v.corners_px, axis=1).mean() > shift for v in got.views
            )
            if moved:
                got.views.append(BoardView(f"frame {got.frames_seen} at {t:.2f} s", corners))
                if on_view is not None:
                    on_view(len(got.views), t)
        if len(got.views) >= want or t >= duration_s:
            break
    if not got.views:
        raise _no_board(cols, rows, f"of the {got.frames_seen} frames read")
    return got
