"""Write frames to a video file: annotated tracking output, or the virtual camera's frames."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from allibot_cli.errors import UsageError


class VideoFileWriter:
    """Frames to a video file (MP4 by default), opened on the first frame."""

    def __init__(self, path: Path, fps: float = 30.0):
        self.path = Path(path)
        self.fps = fps
        self._writer = None
        self.frames = 0
        if not self.path.parent.is_dir():
            raise UsageError(f"{self.path}: directory {self.path.parent} does not exist")

    def write(self, frame: np.ndarray) -> None:
        if self._writer is None:
            codec = "MJPG" if self.path.suffix.lower() == ".avi" else "mp4v"
            h, w = frame.shape[:2]
            self._writer = cv2.VideoWriter(
                str(self.path), cv2.VideoWriter_fourcc(*codec), self.fps, (w, h)
            )
            if not self._writer.isOpened():
                raise UsageError(f"{self.path}: cannot write a video there (use .mp4 or .avi)")
        self._writer.write(frame)
        self.frames += 1

    def close(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None

    def __enter__(self) -> VideoFileWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
