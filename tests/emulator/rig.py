"""A virtual rig for the hardware tests: the emulator (real pty, real HTTP) and a short course.

Real time is expensive, so the course is short (the goal 0.3 m ahead, a 0.15 m circle) and
the gait a brisk one; the camera is 640x480.
"""

from __future__ import annotations

import json
import subprocess
import threading
import time
import urllib.request
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from allibot_cli.config.loading import load_terrain, terrain_text

# Reaches the short course in 1.3-5.7 s in simulation over start poses and the space below.
FAST_GAIT = {"A_K": 30.0, "A_B": 15.0, "T": 2.0}


def short_course(tmp_path: Path, name: str = "hw-short", **course: Any) -> Path:
    """flat-high-friction with a 0.3 m course, a brisk search space, one repeat per point."""
    data = yaml.safe_load(terrain_text("flat-high-friction"))
    data["name"] = name
    data["course"].update(
        {"goal_xy_m": [0.3, 0.0], "acceptance_radius_m": 0.15, "timeout_s": 15.0, **course}
    )
    data["search_space"]["tuned"] = {
        "A_K": {"low": 28, "high": 32},
        "A_B": {"low": 12, "high": 17},
        "T": {"low": 1.8, "high": 2.1},
    }
    data["baseline"] = dict(FAST_GAIT)
    data["evaluation"]["repeats"] = 1
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def course_config(path: Path):
    return load_terrain(str(path))


def truth_calibration(c, marker_height_m: float):
    """A virtual camera's own model (a PinholeCamera) as a stored-style calibration (id 1)."""
    from allibot_cli.vision.calibration import FloorCalibration

    return FloorCalibration.of_known_camera(c, marker_height_m, calibration_id=1)


class InProcessEmulator:
    """`allibot emulate`'s parts in this process: VirtualAlliBot, CameraView, EmulatorServer."""

    def __init__(self, terrain, *, faults: str | None = None, seed: int = 0):
        from allibot_cli.emulator.camera_view import CameraView
        from allibot_cli.emulator.control_server import EmulatorServer
        from allibot_cli.emulator.faults import FaultSpec
        from allibot_cli.emulator.virtual_robot import VirtualAlliBot

        self.robot = VirtualAlliBot(
            terrain, baud=57600, faults=FaultSpec.parse(faults), seed=seed
        ).start()
        self.view = CameraView(self.robot, seed=seed)
        self.server = EmulatorServer(self.robot, self.view).start()
        self.calibration = truth_calibration(self.view.camera.camera, self.robot.marker_height_m)

    @property
    def base_url(self) -> str:
        return self.server.base_url

    def reset_command(self) -> str:
        return f"{emulate_reset_cli()} --port {self.server.port}"

    def close(self) -> None:
        self.server.stop()
        self.robot.close()


def emulate_reset_cli() -> str:
    from tests.conftest import ALLIBOT

    return f"{ALLIBOT} emulate-reset"


def post(base_url: str, path: str) -> dict:
    req = urllib.request.Request(base_url + path, method="POST")
    with urllib.request.urlopen(req, timeout=10) as r:
        return json.load(r)


def get_json(base_url: str, path: str) -> dict:
    with urllib.request.urlopen(base_url + path, timeout=10) as r:
        return json.load(r)


def wait_until(predicate, timeout_s: float = 5.0, poll_s: float = 0.02) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll_s)
    return predicate()


def marker_errors_m(recording: dict, truth_frames: list[list[float]]) -> np.ndarray:
    """For each frame the host used, the larger of its two markers' distance from where the
    emulator drew them in that very frame.

    Frames are matched by their number in the stream: the host records how many frames its
    grabber had read (``frames.number``), the emulator how many it served on each connection.
    The connection is the one that streamed during the episode. (Matching by time would not
    do: on a busy machine a stalled reader receives frames late, in a burst.)
    """
    truth = np.asarray(truth_frames, float)
    frames = recording["frames"]
    times = np.asarray(frames["monotonic_s"])
    during = truth[(truth[:, 1] >= times.min()) & (truth[:, 1] <= times.max())]
    connections, counts = np.unique(during[:, 6], return_counts=True)
    rows = truth[truth[:, 6] == connections[np.argmax(counts)]]
    drawn = {int(n): row[2:6] for n, row in zip(rows[:, 7], rows, strict=True)}
    errors = []
    for number, front, rear in zip(
        frames["number"], frames["front_xy"], frames["rear_xy"], strict=True
    ):
        if front is None or rear is None or number is None or number not in drawn:
            continue
        xy = drawn[number]
        errors.append(
            max(
                float(np.linalg.norm(np.asarray(front) - xy[:2])),
                float(np.linalg.norm(np.asarray(rear) - xy[2:])),
            )
        )
    return np.asarray(errors)


def start_emulate_cli(args: list[str], cwd: Path) -> tuple[subprocess.Popen, dict[str, str]]:
    """Start `allibot emulate` and read the lines it prints before running."""
    import os

    from tests.conftest import ALLIBOT

    proc = subprocess.Popen(
        [str(ALLIBOT), "emulate", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    info: dict[str, str] = {}
    wanted = {"serial", "camera", "reset", "calibrate"}
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not wanted <= set(info):
        line = proc.stdout.readline()
        if not line:
            break
        key, _, value = line.partition(": ")
        info[key.strip()] = value.strip()
    if not wanted <= set(info):
        proc.kill()
        raise AssertionError(f"allibot emulate did not start: {info} {proc.stderr.read()}")
    # Keep reading its log, or a full pipe would stall the emulator's serial loop.
    proc.log_lines = []
    threading.Thread(
        target=lambda: proc.log_lines.extend(iter(proc.stdout.readline, "")), daemon=True
    ).start()
    return proc, info
