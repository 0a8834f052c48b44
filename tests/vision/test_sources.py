"""Camera sources: the virtual camera's MJPEG stream, the newest-frame grabber, recordings."""

from __future__ import annotations

import threading
import time

import cv2
import numpy as np
import pytest

from allibot_cli.vision.mjpeg import MjpegServer
from allibot_cli.vision.source import (
    CameraError,
    FrameGrabber,
    RecordedFrames,
    SourceError,
    iter_frames,
)
from tests.vision import scenes


class CountingScene:
    """Frames whose top-left block shows a frame counter (as a grey level), to tell frames apart."""

    def __init__(self, cam):
        self.base = cam.render(scenes.robot_markers(np.array([0.2, 0.1]), 0.3))
        self.count = 0
        self.stall = threading.Event()
        self.lock = threading.Lock()

    def __call__(self) -> np.ndarray:
        while self.stall.is_set():
            time.sleep(0.01)
        with self.lock:
            self.count += 1
            n = self.count
        frame = self.base.copy()
        frame[:32, :32] = (n * 8) % 256
        return frame

    @staticmethod
    def counter(frame: np.ndarray) -> int:
        return round(float(frame[8:24, 8:24].mean()) / 8)


def test_opencv_reads_the_virtual_camera_http_stream(cam):
    scene = CountingScene(cam)
    with MjpegServer(scene, fps=30) as server:
        assert server.url.startswith("http://127.0.0.1:")
        cap = cv2.VideoCapture(server.url)
        try:
            ok, frame = cap.read()
        finally:
            cap.release()
    assert ok and frame.shape == (scenes.HEIGHT, scenes.WIDTH, 3)
    diff = np.abs(frame[40:].astype(int) - scene.base[40:].astype(int))
    assert diff.mean() < 3  # JPEG at quality 90


def test_grabber_hands_a_slow_reader_the_newest_frame(cam):
    scene = CountingScene(cam)
    with MjpegServer(scene, fps=30) as server, FrameGrabber(server.url) as grabber:
        grabber.next()
        time.sleep(0.5)  # a slow consumer: ~15 frames arrive meanwhile
        frame, t = grabber.latest(max_age_s=0.1)
        assert time.monotonic() - t < 0.1
        newest = scene.count
        assert newest - CountingScene.counter(frame) <= 3
        assert grabber.frames_read >= 12
        f2, t2 = grabber.next(max_age_s=0.1)  # next() waits for a newer frame
        assert t2 > t and CountingScene.counter(f2) > CountingScene.counter(frame)


def test_stale_frames_are_refused_and_a_stalled_source_raises(cam):
    scene = CountingScene(cam)
    with MjpegServer(scene, fps=30) as server:
        grabber = FrameGrabber(server.url, read_timeout_s=1.0)
        try:
            grabber.next()
            scene.stall.set()
            time.sleep(0.3)
            with pytest.raises(CameraError, match="old"):
                grabber.latest(max_age_s=0.1)
            start = time.monotonic()
            with pytest.raises(CameraError, match=r"no frame for 1 s|stopped delivering"):
                grabber.next()
            assert time.monotonic() - start < 2.0
        finally:
            scene.stall.clear()
            grabber.close()


def test_unopenable_sources_fail_fast_with_a_clear_error(tmp_path):
    with pytest.raises(SourceError, match="no such file"):
        RecordedFrames(str(tmp_path / "missing.mp4"))
    junk = tmp_path / "notes.txt"
    junk.write_text("not a video")
    with pytest.raises(SourceError, match="cannot be read as a video"):
        RecordedFrames(str(junk))
    start = time.monotonic()
    with pytest.raises(SourceError, match="cannot be opened"):
        FrameGrabber("http://127.0.0.1:9/stream.mjpg", open_timeout_s=2)
    assert time.monotonic() - start < 3


def test_recordings_give_every_frame_in_order(cam, tmp_path):
    for i in range(3):
        frame = cam.render()
        frame[:32, :32] = i * 8
        cv2.imwrite(str(tmp_path / f"f{i:02d}.png"), frame)
    got = list(iter_frames(str(tmp_path)))
    assert [CountingScene.counter(f) for f, _ in got] == [0, 1, 2]
    assert [t for _, t in got] == pytest.approx([0, 1 / 30, 2 / 30])


def test_virtual_camera_is_deterministic_per_seed():
    markers = scenes.robot_markers(np.array([0.1, 0.0]), 0.2)
    a = scenes.camera(seed=5).render(markers)
    b = scenes.camera(seed=5).render(markers)
    c = scenes.camera(seed=6).render(markers)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
