"""Track a stream of frames to the end (or a frame/time limit) and count what was seen."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from allibot_cli.errors import UsageError
from allibot_cli.vision.tracker import TrackedFrame, Tracker


@dataclass
class TrackingSummary:
    frames: int = 0
    robot_seen: int = 0
    front_seen: int = 0
    rear_seen: int = 0
    goal_seen: int = 0
    wall_s: float = 0.0
    span_s: float = 0.0

    @property
    def detection_rate(self) -> float:
        """Share of frames in which both robot markers were seen."""
        return self.robot_seen / self.frames if self.frames else 0.0

    @property
    def fps(self) -> float:
        """Frames tracked per second of wall-clock time."""
        return self.frames / self.wall_s if self.wall_s > 0 else 0.0

    def describe(self) -> str:
        pct = (lambda n: 100.0 * n / self.frames) if self.frames else (lambda n: 0.0)
        return (
            f"{self.frames} frames over {self.span_s:.2f} s at {self.fps:.1f} fps; robot seen in "
            f"{pct(self.robot_seen):.1f}% (front {pct(self.front_seen):.1f}%, rear "
            f"{pct(self.rear_seen):.1f}%), goal marker in {pct(self.goal_seen):.1f}%"
        )


def run_tracking(
    frames: Iterable[tuple[np.ndarray, float]],
    tracker: Tracker,
    *,
    max_frames: int | None = None,
    max_duration_s: float | None = None,
    on_frame: Callable[[TrackedFrame, np.ndarray], None] | None = None,
) -> TrackingSummary:
    """Track every frame (stopping at ``max_frames`` or ``max_duration_s`` of stream time, or
    Ctrl-C); ``on_frame`` sees each result with its frame."""
    summary = TrackingSummary()
    cal = tracker.calibration
    start = time.perf_counter()
    try:
        for frame, t in frames:
            if summary.frames == 0 and (frame.shape[1], frame.shape[0]) != (
                cal.image_width_px,
                cal.image_height_px,
            ):
                raise UsageError(
                    f"frames are {frame.shape[1]}x{frame.shape[0]} px but the calibration was made "
                    f"for {cal.image_width_px}x{cal.image_height_px}; calibrate at this resolution"
                )
            if max_duration_s is not None and t > max_duration_s:
                break
            tracked = tracker.process(frame, t)
            summary.frames += 1
            summary.span_s = t
            summary.robot_seen += tracked.robot_seen
            summary.front_seen += tracked.front_xy is not None
            summary.rear_seen += tracked.rear_xy is not None
            summary.goal_seen += tracked.goal_seen
            if on_frame is not None:
                on_frame(tracked, frame)
            if max_frames is not None and summary.frames >= max_frames:
                break
    except KeyboardInterrupt:
        pass
    summary.wall_s = time.perf_counter() - start
    return summary
