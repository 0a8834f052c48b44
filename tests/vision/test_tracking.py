"""Marker detection and tracking on synthesised frames with known ground truth."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from allibot_cli.vision.markers import MarkerDetector
from allibot_cli.vision.rig import load_rig
from allibot_cli.vision.tracker import Tracker
from allibot_cli.vision.virtual_camera import RED_BGR, RenderedMarker
from tests.vision import scenes

N_FRAMES = 150


@pytest.fixture(scope="module")
def run(cam):
    """A run from start towards the goal along a weaving path: (frames, centroids, headings)."""
    frames, centroids, headings = [], [], []
    for k in range(N_FRAMES):
        c, h = scenes.robot_pose(k, N_FRAMES)
        frames.append(cam.render(scenes.robot_markers(c, h)))
        centroids.append(c)
        headings.append(h)
    return frames, np.array(centroids), np.array(headings)


def test_red_marker_hue_straddles_zero(run, cam):
    frame = run[0][0]
    c, h = scenes.robot_pose(0, N_FRAMES)
    front = scenes.robot_markers(c, h)[0]
    u, v = np.round(cam.camera.project([[*front.xy_m, front.height_m]])[0]).astype(int)
    hue = cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)[v - 3 : v + 4, u - 3 : u + 4, 0].ravel()
    assert (hue >= 170).any() and (hue <= 10).any(), hue


def test_tracks_a_known_path_within_3_mm_and_1_degree(run, calibration):
    frames, centroids, headings = run
    tracker = Tracker(calibration, load_rig(), scenes.GOAL_XY)
    pos_err, head_err, seen = [], [], 0
    for k, frame in enumerate(frames):
        tr = tracker.process(frame, k / 30)
        if not tr.robot_seen:
            continue
        seen += 1
        pos_err.append(np.linalg.norm(tr.centroid_xy - centroids[k]) * 1000)
        d = (tr.heading_rad - headings[k] + math.pi) % (2 * math.pi) - math.pi
        head_err.append(abs(math.degrees(d)))
        assert tr.goal_seen
        assert np.linalg.norm(tr.goal_xy - scenes.GOAL_XY) < 0.005
    assert seen / len(frames) >= 0.99
    assert np.mean(pos_err) <= 3.0, np.mean(pos_err)
    assert np.mean(head_err) <= 1.0, np.mean(head_err)


def test_search_window_is_used_and_agrees_with_full_frame_search(run):
    frames = run[0]
    rig = load_rig()
    windowed = MarkerDetector(rig)
    fresh = MarkerDetector(rig)
    for frame in frames[:20]:
        a = windowed.detect(frame)
        fresh.reset()
        b = fresh.detect(frame)
        for name in ("front", "rear"):
            assert np.allclose(a[name].xy_px, b[name].xy_px, atol=1e-6)
    assert a["front"].windowed and not b["front"].windowed


def test_a_marker_that_jumps_out_of_the_window_is_found_again(cam):
    det = MarkerDetector(load_rig())
    det.detect(cam.render(scenes.robot_markers(np.array([0.0, 0.0]), 0.0)))
    far = cam.render(scenes.robot_markers(np.array([1.2, -0.5]), 1.0))
    d = det.detect(far)
    truth = cam.camera.project(
        [[*m.xy_m, m.height_m] for m in scenes.robot_markers(np.array([1.2, -0.5]), 1.0)]
    )
    assert d["front"].seen and np.linalg.norm(d["front"].xy_px - truth[0]) < 0.3


def test_small_or_elongated_blobs_count_as_not_seen(cam):
    det = MarkerDetector(load_rig())
    # A red speck 6 mm across: too small.
    d = det.detect(cam.render([RenderedMarker((0.2, 0.0), 0.0, RED_BGR, radius_m=0.003)]))
    assert not d["front"].seen
    # A red stripe (a row of overlapping discs): large but not round.
    stripe = [
        RenderedMarker((0.2 + 0.02 * i, 0.0), 0.0, RED_BGR, radius_m=0.012) for i in range(12)
    ]
    d = det.detect(cam.render(stripe))
    assert d["front"].xy_px is not None and d["front"].area_px > 100
    assert d["front"].roundness < 0.6 and not d["front"].seen
    # A proper marker is round, big enough and of high quality.
    d = det.detect(cam.render(scenes.robot_markers(np.array([0.3, 0.1]), 0.5)))
    assert d["front"].seen and d["front"].roundness > 0.9 and d["front"].quality > 0.9


def test_goal_falls_back_to_the_course_goal_when_its_marker_is_absent(cam):
    tracker = Tracker(scenes.truth_calibration(cam), load_rig(), (1.0, 0.2))
    tr = tracker.process(
        cam.render(scenes.robot_markers(np.array([0.3, 0.1]), 0.5, goal=False)), 0.0
    )
    assert tr.robot_seen and not tr.goal_seen
    assert tuple(tr.goal_xy) == (1.0, 0.2)
    assert tr.observation().goal_xy is None  # the episode loop then uses the course's goal


def test_a_marker_half_out_of_the_window_is_measured_whole(cam):
    rig = load_rig()
    det = MarkerDetector(rig)
    det.detect(cam.render(scenes.robot_markers(np.array([0.0, 0.0]), 0.0)))
    # Move by about one window: the windowed search would only see part of each marker.
    a, b = cam.camera.project([[0.0, 0.0, 0.05], [0.1, 0.0, 0.05]])
    px_per_m = np.linalg.norm(b - a) / 0.1
    # A small cap of each marker past the window's edge: still round enough to pass as seen.
    step = (rig.detection.search_window_px - 0.6 * 0.025 * px_per_m) / px_per_m
    moved = scenes.robot_markers(np.array([step, 0.0]), 0.0)
    d = det.detect(cam.render(moved))
    truth = cam.camera.project([[*m.xy_m, m.height_m] for m in moved])
    assert np.linalg.norm(d["front"].xy_px - truth[0]) < 0.3
    assert np.linalg.norm(d["rear"].xy_px - truth[1]) < 0.3
