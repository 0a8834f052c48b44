"""Draw what was tracked onto a frame (for ``allibot track --show``).

The floor grid is drawn through the calibration (each line sampled densely and projected with
the lens model), so a grid that does not sit on the floor's lines shows a bad calibration.
"""

from __future__ import annotations

import cv2
import numpy as np

from allibot_cli.vision.calibration import FloorCalibration
from allibot_cli.vision.rig import Arena
from allibot_cli.vision.tracker import TrackedFrame

_COLOURS = {"front": (0, 0, 255), "rear": (0, 200, 0), "goal": (255, 80, 0)}


def _polyline(img: np.ndarray, cal: FloorCalibration, pts_xyz: np.ndarray, colour, thickness=1):
    px = cal.floor_to_pixel(pts_xyz)
    cv2.polylines(
        img, [np.round(px * 16).astype(np.int32)], False, colour, thickness, cv2.LINE_AA, 4
    )


def draw_floor_grid(img: np.ndarray, cal: FloorCalibration, arena: Arena, step_m: float = 0.25):
    (x0, x1), (y0, y1) = arena.x_m, arena.y_m
    ts = np.linspace(0, 1, 60)
    for x in np.arange(np.ceil(x0 / step_m) * step_m, x1 + 1e-9, step_m):
        line = np.column_stack([np.full_like(ts, x), y0 + (y1 - y0) * ts, np.zeros_like(ts)])
        _polyline(img, cal, line, (200, 200, 200) if abs(x) > 1e-9 else (255, 255, 255))
    for y in np.arange(np.ceil(y0 / step_m) * step_m, y1 + 1e-9, step_m):
        line = np.column_stack([x0 + (x1 - x0) * ts, np.full_like(ts, y), np.zeros_like(ts)])
        _polyline(img, cal, line, (200, 200, 200) if abs(y) > 1e-9 else (255, 255, 255))


def annotate(
    img: np.ndarray, tracked: TrackedFrame, cal: FloorCalibration, arena: Arena
) -> np.ndarray:
    """A copy of ``img`` with the floor grid, the markers, the heading arrow and the goal."""
    out = img.copy()
    draw_floor_grid(out, cal, arena)
    for name, det in tracked.detections.items():
        if det.xy_px is None:
            continue
        centre = tuple(round(v) for v in det.xy_px)
        colour = _COLOURS.get(name, (255, 255, 255))
        cv2.circle(out, centre, 12, colour if det.seen else (128, 128, 128), 2, cv2.LINE_AA)
        cv2.putText(
            out,
            name,
            (centre[0] + 14, centre[1] - 8),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.45,
            colour,
            1,
            cv2.LINE_AA,
        )
    if tracked.robot_seen:
        h = cal.marker_height_m
        c, heading = tracked.centroid_xy, tracked.heading_rad
        tip = c + 0.15 * np.array([np.cos(heading), np.sin(heading)])
        a, b = cal.floor_to_pixel(np.array([[*c, h], [*tip, h]]))
        cv2.arrowedLine(
            out,
            tuple(np.round(a).astype(int)),
            tuple(np.round(b).astype(int)),
            (0, 255, 255),
            2,
            cv2.LINE_AA,
            tipLength=0.25,
        )
    if tracked.goal_xy is not None:
        g = cal.floor_to_pixel(np.array([[*tracked.goal_xy, 0.0]]))[0]
        cv2.drawMarker(out, tuple(np.round(g).astype(int)), (255, 80, 0), cv2.MARKER_CROSS, 18, 2)
    cv2.putText(
        out,
        f"t={tracked.time_s:.2f}s",
        (8, 20),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.55,
        (255, 255, 255),
        1,
        cv2.LINE_AA,
    )
    return out
