"""What the overhead camera sees of the virtual Alli-bot: frames for the MJPEG server.

Each frame is rendered by the vision package's :class:`~allibot_cli.vision.virtual_camera.
VirtualCamera` (a distorting lens, sensor noise, uneven light) from the robot's true pose at
that instant: the red disc on the front torso, the green one on the rear torso, the blue goal
marker on the floor. On request the scene is a chessboard instead, carried through a tour of
poses (flat on the floor across the arena, then held at tilts) so ``allibot calibrate
--source URL`` collects its views; the tour restarts for every client that connects, so its
first view is always the reference one, flat with its first inner corner at the floor origin.

Camera dropouts (``--faults camera_dropout=P``, or :meth:`CameraView.set_camera` by hand)
hold the stream: no frame is delivered while the camera is out, as when a USB camera stalls.

Ground truth: every rendered frame's monotonic time, the marker positions drawn in it, and its
number on the stream connection that got it (the count the host's frame grabber keeps).
"""

from __future__ import annotations

import random
import threading
import time
from collections import deque
from typing import Any

import numpy as np

from allibot_cli.emulator.virtual_robot import VirtualAlliBot

BOARD_GRID = (9, 6)  # inner corners
BOARD_SQUARE_M = 0.05
BOARD_HOLD_S = 0.25  # each pose of the tour is held this long
MARKER_RADIUS_M = 0.025
# (first inner corner x, y, yaw deg) flat on the floor; the first is the floor frame's origin.
FLOOR_POSES = [
    (0.0, 0.0, 0.0),
    (-0.4, -0.6, 12),
    (0.6, -0.6, -8),
    (1.0, -0.55, 15),
    (-0.4, 0.35, -14),
    (0.5, 0.3, 6),
    (1.0, 0.35, -18),
    (0.3, -0.2, 9),
    (-0.3, -0.1, -5),
    (1.0, -0.1, 19),
]
# (centre x, y, z m, tilt deg, tilt axis deg, yaw deg): held up, the views that pin the focal
# length for the parallax correction of the raised markers.
HELD_POSES = [
    (0.2, 0.2, 0.5, 35, 0, 10),
    (0.8, -0.2, 0.6, 35, 90, -20),
    (0.5, 0.0, 0.8, 40, 45, 25),
    (0.0, -0.3, 0.4, 30, 135, -5),
    (1.0, 0.3, 0.5, 35, 200, 15),
    (0.5, 0.3, 0.7, 30, -60, -25),
]


class CameraView:
    """Thread-safe frame provider for :class:`~allibot_cli.vision.mjpeg.MjpegServer`."""

    def __init__(
        self,
        robot: VirtualAlliBot,
        *,
        width: int = 640,
        height: int = 480,
        seed: int = 0,
        board: bool = False,
        noise_sigma: float = 2.0,
    ):
        from allibot_cli.vision.virtual_camera import (
            BLUE_BGR,
            GREEN_BGR,
            RED_BGR,
            Chessboard,
            VirtualCamera,
        )

        self.robot = robot
        self.camera = VirtualCamera.overhead(
            width, height, noise_sigma=noise_sigma, lighting=0.25, blur_sigma_px=0.6, seed=seed
        )
        self._colours = (RED_BGR, GREEN_BGR, BLUE_BGR)
        cols, rows = BOARD_GRID
        floor = [
            Chessboard.on_floor(cols, rows, BOARD_SQUARE_M, (x, y), yaw)
            for x, y, yaw in FLOOR_POSES
        ]
        held = [
            Chessboard.held(cols, rows, BOARD_SQUARE_M, (x, y, z), t, a, yaw)
            for x, y, z, t, a, yaw in HELD_POSES
        ]
        # Flat and held views alternate, so that a short capture gets both kinds.
        self._tour = [b for pair in zip(floor, held, strict=False) for b in pair]
        self._tour += floor[len(held) :]
        self._board = board
        self._tour_start = time.monotonic()
        self._render_lock = threading.Lock()
        self._state = threading.Condition()
        self._manual_off = False
        self._dropout_until = 0.0
        self._dropouts = 0
        self._closing = False
        spec = robot.faults
        self._dropout_p, self._dropout_s = spec.camera_dropout, spec.camera_dropout_ms / 1000
        self._rng = random.Random(seed * 2 + 7)
        self._count = 0
        # (index, render time, marker positions drawn or None, stream connection, its frame #)
        self.frames: deque[tuple[int, float, tuple[float, ...] | None, int, int]] = deque(
            maxlen=200_000
        )
        self._client = threading.local()  # the stream connection this thread serves
        self._connections = 0

    # -- controls -----------------------------------------------------------------------------

    def set_board(self, on: bool) -> None:
        with self._state:
            self._board = on
            self._tour_start = time.monotonic()

    @property
    def board(self) -> bool:
        return self._board

    def set_camera(self, on: bool) -> None:
        """Unplug (False) or plug back (True) the camera."""
        with self._state:
            self._manual_off = not on
            self._state.notify_all()

    def client_connected(self) -> None:
        """A stream client connected (called in the thread that will serve it)."""
        with self._state:
            self._tour_start = time.monotonic()
            self._connections += 1
            self._client.id = self._connections
        self._client.served = 0

    def close(self) -> None:
        with self._state:
            self._closing = True
            self._state.notify_all()

    @property
    def dropouts(self) -> int:
        return self._dropouts

    def truth(self, since_s: float = 0.0) -> list[list[float]]:
        """``[index, time_s, front x, y, rear x, y, connection, number]`` of each robot frame
        rendered since ``since_s``: ``number`` counts the frames served on that stream
        connection (1 = its first), which is the count a reader of the stream sees."""
        return [[i, t, *xy, c, n] for i, t, xy, c, n in list(self.frames) if t >= since_s and xy]

    # -- frames -------------------------------------------------------------------------------

    def __call__(self) -> np.ndarray:
        self._wait_while_out()
        with self._render_lock:
            self._count += 1
            index = self._count
            if self._dropout_p > 0 and self._rng.random() < self._dropout_p:
                with self._state:
                    self._dropout_until = time.monotonic() + self._dropout_s
                    self._dropouts += 1
            if self._board:
                frame, drawn = self._board_frame(), None
            else:
                frame, drawn = self._robot_frame()
            now = time.monotonic()
            connection = getattr(self._client, "id", 0)
            if connection:
                self._client.served += 1
            self.frames.append((index, now, drawn, connection, getattr(self._client, "served", 0)))
        return frame

    def _wait_while_out(self) -> None:
        with self._state:
            while not self._closing:
                left = self._dropout_until - time.monotonic()
                if not self._manual_off and left <= 0:
                    return
                self._state.wait(left if left > 0 and not self._manual_off else 0.05)

    def _robot_frame(self) -> tuple[np.ndarray, tuple[float, ...]]:
        from allibot_cli.vision.virtual_camera import RenderedMarker

        pose = self.robot.pose()
        h = self.robot.marker_height_m
        red, green, blue = self._colours
        # Painted in order: the goal on the floor first, so the robot passing over it hides it.
        markers: list[Any] = [
            RenderedMarker(self.robot.goal_xy, 0.0, blue, MARKER_RADIUS_M),
            RenderedMarker(tuple(pose.front_xy), h, red, MARKER_RADIUS_M),
            RenderedMarker(tuple(pose.rear_xy), h, green, MARKER_RADIUS_M),
        ]
        drawn = (*map(float, pose.front_xy), *map(float, pose.rear_xy))
        return self.camera.render(markers), drawn

    def _board_frame(self) -> np.ndarray:
        k = int((time.monotonic() - self._tour_start) / BOARD_HOLD_S) % len(self._tour)
        return self.camera.render(board=self._tour[k])
