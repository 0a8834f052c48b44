"""The virtual Alli-bot: the firmware's targets drive the PyBullet robot in real time, the
virtual camera shows it over HTTP, the control API resets it, the faults drop camera frames."""

from __future__ import annotations

import time
import urllib.request

import cv2
import numpy as np
import pytest

from allibot_cli.config import load_terrain
from allibot_cli.core.gait import joint_angles
from allibot_cli.core.params import GaitParams
from allibot_cli.emulator.faults import FaultSpec
from allibot_cli.link.serial_link import SerialLink
from allibot_cli.robot import ALLI_BOT
from tests.emulator.rig import FAST_GAIT, InProcessEmulator, post, wait_until

GAIT = GaitParams.from_symbols({**FAST_GAIT, "A_H": 30.0, "N_dphi": 1.0})


@pytest.fixture(scope="module")
def emulator():
    emu = InProcessEmulator(load_terrain("flat-high-friction"), seed=4)
    yield emu
    emu.close()


def walk(link: SerialLink, seconds: float, rate_hz: float = 30.0) -> None:
    t0 = time.monotonic()
    for k in range(round(seconds * rate_hz)):
        link.send_joint_targets(joint_angles(k / rate_hz, GAIT, 0.0, 0.0, ALLI_BOT))
        time.sleep(max(0.0, t0 + (k + 1) / rate_hz - time.monotonic()))


def fetch_frame(base_url: str) -> np.ndarray:
    with urllib.request.urlopen(base_url + "/frame.jpg", timeout=10) as r:
        return cv2.imdecode(np.frombuffer(r.read(), np.uint8), cv2.IMREAD_COLOR)


@pytest.mark.slow
def test_targets_walk_the_robot_stop_halts_it_and_reset_puts_it_back(emulator):
    robot = emulator.robot
    post(emulator.base_url, "/reset")
    start = robot.pose().centroid_xy
    with SerialLink(robot.path) as link:
        link.hello()
        walk(link, 3.0)
        link.send_stop()
        assert wait_until(lambda: robot.mode == "stopped")
        time.sleep(0.5)  # the safe pose settles
        stopped = robot.pose().centroid_xy
        time.sleep(0.5)
        assert np.linalg.norm(robot.pose().centroid_xy - stopped) < 0.005  # it stays put
    assert stopped[0] - start[0] > 0.05  # it walked forward
    w = robot.walks()[-1]
    assert w.ended_by == "stop" and w.end_s - w.start_s == pytest.approx(3.0, abs=0.3)

    post(emulator.base_url, "/reset")
    back = robot.pose().centroid_xy
    assert np.linalg.norm(back - np.zeros(2)) < 0.05


@pytest.mark.slow
def test_a_cut_link_trips_the_robots_watchdog(emulator):
    robot = emulator.robot
    with SerialLink(robot.path) as link:
        link.hello()
        walk(link, 0.5)
        robot.serial.cut_link()
        try:
            walk(link, 1.3)  # past the watchdog (0.5 s) and the host's link timeout (1 s)
            assert robot.mode == "watchdog"
            assert robot.walks()[-1].ended_by == "watchdog"
            assert link.link_lost()
        finally:
            robot.serial.restore_link()
            link.send_stop()


def test_the_camera_shows_the_robot_where_it_is(emulator):
    from allibot_cli.vision.rig import load_rig
    from allibot_cli.vision.tracker import Tracker

    frame = fetch_frame(emulator.base_url)
    pose = emulator.robot.pose()
    tracked = Tracker(emulator.calibration, load_rig()).process(frame, 0.0)
    assert tracked.robot_seen and tracked.goal_seen
    assert np.linalg.norm(tracked.front_xy - pose.front_xy) < 0.003
    assert np.linalg.norm(tracked.rear_xy - pose.rear_xy) < 0.003
    assert np.linalg.norm(tracked.goal_xy - np.array(emulator.robot.goal_xy)) < 0.003


def test_the_board_tour_starts_at_the_floor_origin(emulator):
    from allibot_cli.vision.chessboard import find_corners

    post(emulator.base_url, "/board/on")
    try:
        corners = find_corners(fetch_frame(emulator.base_url), 9, 6)
        assert corners is not None
        origin_px = emulator.view.camera.camera.project(np.zeros((1, 3)))[0]
        assert np.linalg.norm(corners[0] - origin_px) < 1.0
    finally:
        post(emulator.base_url, "/board/off")


def test_camera_dropout_faults_hold_the_stream():
    assert FaultSpec.parse("camera_dropout=0.1,camera_dropout_ms=400").camera_dropout_ms == 400
    from allibot_cli.vision.source import FrameGrabber

    emu = InProcessEmulator(
        load_terrain("flat-high-friction"), faults="camera_dropout=0.1,camera_dropout_ms=400"
    )
    try:
        arrivals = []
        with FrameGrabber(emu.server.url) as grabber:
            end = time.monotonic() + 2.5
            while time.monotonic() < end:
                arrivals.append(grabber.next()[1])
        gaps = np.diff(arrivals)
        assert emu.view.dropouts > 0
        assert gaps.max() > 0.35  # a 400 ms hole in the stream
        assert np.median(gaps) < 0.05  # and 30 fps around it
    finally:
        emu.close()
