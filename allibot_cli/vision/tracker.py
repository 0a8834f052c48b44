"""Frames in, robot pose on the floor out: marker detection + floor calibration.

The front (red) and rear (green) markers give the centroid x_c = (x_a + x_b) / 2 and heading
atan2(a_y - b_y, a_x - b_x) (the paper's definitions); the goal is the goal marker when it is
configured and seen, else the course's goal given to the tracker (or ``None``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from allibot_cli.core.plant import Observation
from allibot_cli.vision.calibration import FloorCalibration
from allibot_cli.vision.markers import MarkerDetection, MarkerDetector
from allibot_cli.vision.rig import RigConfig


@dataclass(frozen=True)
class TrackedFrame:
    """One frame's result; floor positions in metres, ``None`` where a marker was not seen."""

    time_s: float
    front_xy: np.ndarray | None
    rear_xy: np.ndarray | None
    goal_xy: np.ndarray | None
    goal_seen: bool
    detections: dict[str, MarkerDetection]

    @property
    def robot_seen(self) -> bool:
        return self.front_xy is not None and self.rear_xy is not None

    @property
    def centroid_xy(self) -> np.ndarray | None:
        return (self.front_xy + self.rear_xy) / 2 if self.robot_seen else None

    @property
    def heading_rad(self) -> float | None:
        if not self.robot_seen:
            return None
        d = self.front_xy - self.rear_xy
        return math.atan2(d[1], d[0])

    def observation(self) -> Observation:
        """What the episode loop reads (the goal only when the camera sees it)."""
        return Observation(
            self.time_s, self.front_xy, self.rear_xy, self.goal_xy if self.goal_seen else None
        )


class Tracker:
    """Combines a :class:`MarkerDetector` and a :class:`FloorCalibration`.

    Marker heights come from the rig (``markers.<name>.height_m``), or, where that is null, the
    height the calibration was made for.
    """

    def __init__(
        self,
        calibration: FloorCalibration,
        rig: RigConfig,
        course_goal_xy: tuple[float, float] | None = None,
    ):
        self.calibration = calibration
        self.detector = MarkerDetector(rig)
        self.course_goal = None if course_goal_xy is None else np.asarray(course_goal_xy, float)
        self.heights = {
            name: calibration.marker_height_m if spec.height_m is None else spec.height_m
            for name, spec in self.detector.specs.items()
        }

    def reset(self) -> None:
        self.detector.reset()

    def _floor(self, det: MarkerDetection | None) -> np.ndarray | None:
        if det is None or not det.seen:
            return None
        return self.calibration.pixel_to_floor(det.xy_px[None], self.heights[det.name])[0]

    def process(self, frame: np.ndarray, time_s: float) -> TrackedFrame:
        dets = self.detector.detect(frame)
        goal = self._floor(dets.get("goal"))
        goal_seen = goal is not None
        return TrackedFrame(
            time_s=time_s,
            front_xy=self._floor(dets["front"]),
            rear_xy=self._floor(dets["rear"]),
            goal_xy=goal if goal_seen else self.course_goal,
            goal_seen=goal_seen,
            detections=dets,
        )
