"""Speed of the overhead-camera vision, printed as JSON.

- ms per frame to detect both robot markers (front, rear) at 640x480 and 1280x720, searching
  the full frame and searching the window around the last position;
- the age of a frame when its detection is done, reading the virtual camera's HTTP MJPEG
  stream at 30 fps through the newest-frame grabber (the age counts from the moment the frame
  was produced, so it includes JPEG encoding, HTTP, decoding and detection).

Targets: <= 2 ms (640x480) and <= 6 ms (1280x720) full frame, <= 0.5 ms windowed, age < 50 ms.

    .venv/bin/python benchmarks/vision_speed.py [--threads N] [--seconds S]
"""

from __future__ import annotations

import argparse
import json
import math
import threading
import time

import cv2
import numpy as np

from allibot_cli.vision.markers import MarkerDetector
from allibot_cli.vision.mjpeg import MjpegServer
from allibot_cli.vision.rig import load_rig
from allibot_cli.vision.source import FrameGrabber
from allibot_cli.vision.virtual_camera import GREEN_BGR, RED_BGR, RenderedMarker, VirtualCamera

BITS = 16
BLOCK = 8


def robot_frames(width: int, height: int, n: int, seed: int = 0) -> list[np.ndarray]:
    cam = VirtualCamera.overhead(
        width,
        height,
        hfov_deg=62 if width / height < 1.5 else 75,
        noise_sigma=2.0,
        lighting=0.3,
        blur_sigma_px=0.7,
        seed=seed,
    )
    frames = []
    for k in range(n):
        s = k / max(n - 1, 1)
        c = np.array([-0.2 + 1.2 * s, 0.25 * math.sin(2 * math.pi * s)])
        h = 0.4 * math.sin(2 * math.pi * s)
        d = 0.07 * np.array([math.cos(h), math.sin(h)])
        frames.append(
            cam.render(
                [
                    RenderedMarker(tuple(c + d), 0.05, RED_BGR),
                    RenderedMarker(tuple(c - d), 0.05, GREEN_BGR),
                ]
            )
        )
    return frames


def time_detection(frames: list[np.ndarray], windowed: bool, repeats: int) -> dict:
    rig = load_rig()
    rig = rig.model_copy(update={"markers": rig.markers.model_copy(update={"goal": None})})
    det = MarkerDetector(rig)
    det.detect(frames[0])
    per_frame = []
    seen = 0
    for r in range(repeats):
        # Back and forth along the path, so the windowed search never sees a jump.
        for f in frames if r % 2 == 0 else frames[::-1]:
            if not windowed:
                det.reset()
            t = time.perf_counter()
            out = det.detect(f)
            per_frame.append(time.perf_counter() - t)
            seen += out["front"].seen and out["rear"].seen and out["front"].windowed == windowed
    ms = np.array(per_frame) * 1000
    return {
        "ms_mean": round(float(ms.mean()), 3),
        "ms_median": round(float(np.median(ms)), 3),
        "ms_p95": round(float(np.percentile(ms, 95)), 3),
        "frames": len(ms),
        "detected_as_asked": round(seen / len(ms), 4),
    }


def stamp(frame: np.ndarray, index: int) -> np.ndarray:
    out = frame.copy()
    for b in range(BITS):
        out[:BLOCK, b * BLOCK : (b + 1) * BLOCK] = 255 if (index >> b) & 1 else 0
    return out


def read_stamp(frame: np.ndarray) -> int:
    gray = frame[:BLOCK, : BITS * BLOCK].mean(axis=(0, 2)).reshape(BITS, BLOCK).mean(axis=1)
    return int(sum(1 << b for b in range(BITS) if gray[b] > 127))


def stream_age(seconds: float) -> dict:
    frames = robot_frames(640, 480, 30, seed=1)
    produced: dict[int, float] = {}
    lock = threading.Lock()
    counter = [0]

    def provider() -> np.ndarray:
        with lock:
            counter[0] += 1
            k = counter[0]
        produced[k] = time.monotonic()
        return stamp(frames[k % len(frames)], k)

    det = MarkerDetector(load_rig())
    ages, seen = [], 0
    with MjpegServer(provider, fps=30) as server, FrameGrabber(server.url) as grabber:
        end = time.monotonic() + seconds
        grabber.next()
        while time.monotonic() < end:
            frame, _ = grabber.next(max_age_s=0.5)
            out = det.detect(frame)
            done = time.monotonic()
            seen += out["front"].seen and out["rear"].seen
            ages.append(done - produced[read_stamp(frame)])
        sent = server.frames_sent
    ms = np.array(ages) * 1000
    return {
        "fps_served": 30,
        "frames_served": sent,
        "frames_detected": len(ms),
        "age_ms_mean": round(float(ms.mean()), 2),
        "age_ms_p95": round(float(np.percentile(ms, 95)), 2),
        "age_ms_max": round(float(ms.max()), 2),
        "robot_seen": round(seen / len(ms), 4),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--threads", type=int, default=None, help="cv2.setNumThreads (default: OpenCV's)"
    )
    ap.add_argument("--seconds", type=float, default=5.0, help="how long to read the stream")
    ap.add_argument("--repeats", type=int, default=10)
    args = ap.parse_args()
    if args.threads is not None:
        cv2.setNumThreads(args.threads)
    result: dict = {"opencv": cv2.__version__, "threads": cv2.getNumThreads(), "detection": {}}
    for w, h in ((640, 480), (1280, 720)):
        frames = robot_frames(w, h, 60)  # ~2 cm a frame: a fast robot filmed at 30 fps
        result["detection"][f"{w}x{h}"] = {
            "full_frame": time_detection(frames, windowed=False, repeats=args.repeats),
            "search_window": time_detection(frames, windowed=True, repeats=args.repeats),
        }
    result["http_stream_640x480"] = stream_age(args.seconds)
    result["targets"] = {
        "full_frame_ms": {"640x480": 2.0, "1280x720": 6.0},
        "search_window_ms": 0.5,
        "frame_age_ms": 50.0,
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
