"""Synthesised scenes shared by the vision and CLI tests: the camera of the issue (2 m above a
2 m x 1.5 m arena, a distorting lens, slightly off nadir), calibration views and a robot path."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from allibot_cli.vision.calibration import FloorCalibration
from allibot_cli.vision.virtual_camera import (
    BLUE_BGR,
    GREEN_BGR,
    RED_BGR,
    Chessboard,
    RenderedMarker,
    VirtualCamera,
)

RIGS_DIR = Path(__file__).resolve().parents[2] / "configs" / "rigs"
WIDTH, HEIGHT = 800, 600
GRID = (9, 6)
SQUARE_M = 0.04
MARKER_HEIGHT_M = 0.05
MARKER_SPACING_M = 0.14  # front to rear marker on the robot's back
GOAL_XY = (1.0, 0.0)
ARENA_X = (-0.5, 1.5)
ARENA_Y = (-0.75, 0.75)

FLOOR_SPOTS = [
    (0.0, 0.0, 0.0),  # the reference view: first inner corner at the floor origin, rows along x
    (-0.4, -0.65, 12),
    (0.6, -0.65, -8),
    (1.1, -0.6, 15),
    (-0.4, 0.4, -14),
    (0.5, 0.35, 6),
    (1.1, 0.4, -18),
    (0.3, -0.2, 9),
    (-0.3, -0.1, -5),
    (1.1, -0.1, 19),
]
TILTED = [  # centre x, y, z (m), tilt, tilt axis, yaw (deg)
    (0.2, 0.2, 0.5, 35, 0, 10),
    (0.8, -0.2, 0.6, 35, 90, -20),
    (0.5, 0.0, 0.8, 40, 45, 25),
    (0.0, -0.3, 0.4, 30, 135, -5),
    (1.0, 0.3, 0.5, 35, 200, 15),
    (0.5, 0.3, 0.7, 30, -60, -25),
]


def camera(seed: int = 1, **kw) -> VirtualCamera:
    opts = {"noise_sigma": 2.0, "lighting": 0.3, "blur_sigma_px": 0.7, "seed": seed, **kw}
    return VirtualCamera.overhead(WIDTH, HEIGHT, **opts)


def floor_boards() -> list[Chessboard]:
    return [Chessboard.on_floor(*GRID, SQUARE_M, (x, y), yaw) for x, y, yaw in FLOOR_SPOTS]


def tilted_boards() -> list[Chessboard]:
    return [Chessboard.held(*GRID, SQUARE_M, (x, y, z), t, a, yaw) for x, y, z, t, a, yaw in TILTED]


def truth_calibration(
    cam: VirtualCamera, marker_height_m: float = MARKER_HEIGHT_M
) -> FloorCalibration:
    """The virtual camera's own model as a calibration (to test tracking apart from fitting)."""
    return FloorCalibration.of_known_camera(cam.camera, marker_height_m)


def arena_points(n_x: int = 21, n_y: int = 16, height_m: float = 0.0) -> np.ndarray:
    gx, gy = np.meshgrid(np.linspace(*ARENA_X, n_x), np.linspace(*ARENA_Y, n_y))
    return np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, height_m)])


def robot_pose(k: int, n: int) -> tuple[np.ndarray, float]:
    """Centroid and heading at step k of n: start to goal along a weaving path."""
    s = k / (n - 1)
    x = -0.2 + 1.25 * s
    y = 0.25 * math.sin(2 * math.pi * s)
    heading = math.atan2(0.25 * 2 * math.pi * math.cos(2 * math.pi * s), 1.25)
    heading += math.radians(12) * math.sin(9 * math.pi * s)  # body undulation
    return np.array([x, y]), heading


def robot_markers(centroid: np.ndarray, heading: float, goal: bool = True) -> list[RenderedMarker]:
    d = 0.5 * MARKER_SPACING_M * np.array([math.cos(heading), math.sin(heading)])
    out = [
        RenderedMarker(tuple(centroid + d), MARKER_HEIGHT_M, RED_BGR),
        RenderedMarker(tuple(centroid - d), MARKER_HEIGHT_M, GREEN_BGR),
    ]
    if goal:
        out.append(RenderedMarker(GOAL_XY, 0.0, BLUE_BGR))
    return out
