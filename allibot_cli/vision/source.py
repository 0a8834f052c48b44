"""Camera sources: everything ``cv2.VideoCapture`` opens, plus folders of images.

Two ways to read them:

- :class:`FrameGrabber` for live sources (a device index, an http/rtsp URL). A thread reads
  continuously and keeps only the newest frame with the time it arrived, because
  ``cv2.VideoCapture`` queues frames and a slow reader would otherwise work on images seconds
  old. Frames older than ``max_age_s`` are refused; a source that does not open, or stops
  delivering for ``read_timeout_s``, raises instead of hanging.
- :class:`RecordedFrames` for files (a video, a folder of images, one image): every frame in
  order, timed by the file's own clock, so a recorded experiment is analysed frame by frame.

:func:`open_source` picks the right one.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from allibot_cli.errors import BackendError, UsageError

IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp"}
# OpenCV warns on stderr about sources it cannot open; allibot reports them itself, in one line.
cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)

SOURCE_KINDS = "a device index (0), a video file, a folder of images, or an http(s)/rtsp URL"


class SourceError(UsageError):
    """The source cannot be opened or read at all."""


class CameraError(BackendError):
    """A live source stopped delivering, or only delivers stale frames."""


class EndOfStream(CameraError):
    """A recorded source has no more frames (or a live stream was closed by its server)."""


def is_live(source: str) -> bool:
    return source.isdigit() or "://" in source


class RecordedFrames:
    """Every frame of a video file, an image folder or one image, with its time in seconds."""

    def __init__(self, source: str):
        self.source = source
        path = Path(source)
        if not path.exists():
            raise SourceError(f"source {source}: no such file or folder; allowed: {SOURCE_KINDS}")
        self._files: list[Path] | None = None
        self._cap = None
        self.fps = 30.0
        if path.is_dir():
            self._files = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
            if not self._files:
                raise SourceError(
                    f"source {source}: the folder holds no images "
                    f"({', '.join(sorted(IMAGE_SUFFIXES))})"
                )
        elif path.suffix.lower() in IMAGE_SUFFIXES:
            self._files = [path]
        else:
            self._cap = cv2.VideoCapture(str(path))
            if not self._cap.isOpened():
                raise SourceError(
                    f"source {source}: cannot be read as a video; allowed: {SOURCE_KINDS}"
                )
            fps = self._cap.get(cv2.CAP_PROP_FPS)
            self.fps = fps if fps and fps > 0 else 30.0
        self._index = 0

    @property
    def names(self) -> list[str]:
        return [p.name for p in self._files] if self._files is not None else []

    def read(self) -> tuple[np.ndarray, float] | None:
        """The next frame and its time, or ``None`` at the end."""
        if self._files is not None:
            while self._index < len(self._files):
                path = self._files[self._index]
                self._index += 1
                frame = cv2.imread(str(path), cv2.IMREAD_COLOR)
                if frame is None:
                    raise SourceError(f"source {path}: not a readable image")
                return frame, (self._index - 1) / self.fps
            return None
        ok, frame = self._cap.read()
        if not ok:
            return None
        t = self._index / self.fps
        self._index += 1
        return frame, t

    def __iter__(self) -> Iterator[tuple[np.ndarray, float]]:
        while (item := self.read()) is not None:
            yield item

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None


class FrameGrabber:
    """Reads a live source in a thread and keeps only the newest frame.

    ``latest()`` returns the newest frame; ``next()`` waits for one newer than the last it
    returned. Both give ``(frame, t)`` with ``t`` from ``time.monotonic()`` at arrival. Thread
    safe for one consumer. Use as a context manager or call :meth:`close`.
    """

    def __init__(self, source: str, *, open_timeout_s: float = 5.0, read_timeout_s: float = 2.0):
        self.source = source
        self.read_timeout_s = read_timeout_s
        if source.isdigit():
            cap = cv2.VideoCapture(int(source))
        else:
            params = [
                cv2.CAP_PROP_OPEN_TIMEOUT_MSEC,
                int(open_timeout_s * 1000),
                cv2.CAP_PROP_READ_TIMEOUT_MSEC,
                int(read_timeout_s * 1000),
            ]
            cap = cv2.VideoCapture(source, cv2.CAP_FFMPEG, params)
        if not cap.isOpened():
            cap.release()
            raise SourceError(f"source {source}: cannot be opened; allowed: {SOURCE_KINDS}")
        self._cap = cap
        self._cond = threading.Condition()
        self._frame: np.ndarray | None = None
        self._t = 0.0
        self._count = 0
        self._returned = 0
        self._ended = False
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"grabber {source}", daemon=True)
        self._thread.start()
        try:
            self._wait(0, open_timeout_s)
        except CameraError:
            self.close()
            raise

    def _run(self) -> None:
        while not self._stop.is_set():
            ok, frame = self._cap.read()
            now = time.monotonic()
            with self._cond:
                if not ok:
                    self._ended = True
                    self._cond.notify_all()
                    return
                self._frame, self._t = frame, now
                self._count += 1
                self._cond.notify_all()

    def _ended_message(self) -> str:
        return f"source {self.source}: stopped delivering frames (stream ended or read timed out)"

    def _wait(self, after: int, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while self._count <= after:
                if self._ended:
                    raise EndOfStream(self._ended_message())
                left = deadline - time.monotonic()
                if left <= 0:
                    raise CameraError(
                        f"source {self.source}: no frame for {timeout_s:g} s; is the camera "
                        "connected and streaming?"
                    )
                self._cond.wait(left)

    @property
    def frames_read(self) -> int:
        """Frames the thread has received (most are dropped when the consumer is slower)."""
        return self._count

    def latest(self, max_age_s: float | None = None) -> tuple[np.ndarray, float]:
        """The newest frame; raises :class:`CameraError` if it is older than ``max_age_s``."""
        self._wait(0, self.read_timeout_s)
        with self._cond:
            frame, t, n = self._frame, self._t, self._count
        age = time.monotonic() - t
        if max_age_s is not None and age > max_age_s:
            if self._ended:
                raise EndOfStream(self._ended_message())
            raise CameraError(
                f"source {self.source}: newest frame is {age * 1000:.0f} ms old, more than the "
                f"allowed {max_age_s * 1000:.0f} ms (camera.max_frame_age_s)"
            )
        self._returned = n
        return frame, t

    def next(self, max_age_s: float | None = None) -> tuple[np.ndarray, float]:
        """The newest frame that is newer than the last one returned."""
        self._wait(self._returned, self.read_timeout_s)
        return self.latest(max_age_s)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=self.read_timeout_s + 1)
        if not self._thread.is_alive():  # releasing under a blocked read() can crash FFmpeg
            self._cap.release()

    def __enter__(self) -> FrameGrabber:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_source(source: str, *, open_timeout_s: float = 5.0, read_timeout_s: float = 2.0):
    """A :class:`FrameGrabber` for a live source, :class:`RecordedFrames` for a file or folder."""
    if is_live(source):
        return FrameGrabber(source, open_timeout_s=open_timeout_s, read_timeout_s=read_timeout_s)
    return RecordedFrames(source)


def iter_frames(
    source: str,
    *,
    open_timeout_s: float = 5.0,
    read_timeout_s: float = 2.0,
    max_age_s: float | None = None,
) -> Iterator[tuple[np.ndarray, float]]:
    """Frames and their times in seconds from the first: every frame of a recording, or the
    newest frame each time for a live source (until its stream ends). The source is opened
    here, so a bad one fails before the first frame is asked for."""
    stream = open_source(source, open_timeout_s=open_timeout_s, read_timeout_s=read_timeout_s)
    return _frames_of(stream, max_age_s)


def _frames_of(stream, max_age_s: float | None) -> Iterator[tuple[np.ndarray, float]]:
    try:
        if isinstance(stream, RecordedFrames):
            yield from stream
            return
        t0 = None
        while True:
            try:
                frame, t = stream.next(max_age_s)
            except EndOfStream:
                return
            t0 = t if t0 is None else t0
            yield frame, t - t0
    finally:
        stream.close()
