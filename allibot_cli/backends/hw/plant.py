"""``HwPlant``: the real rig, an overhead camera and the robot over a serial (XBee) link.

- *reset*: STOP, then the operator returns the robot to the course start
  (:mod:`.operator`); the plant waits until both markers are seen, still, near the start, and
  opens a fresh session with HELLO. The clock starts at the first frame after that.
- *observe*: the newest camera frame from a grabber thread (never an older one: frames past
  the rig's ``camera.max_frame_age_s`` count as not seen), markers detected and mapped to the
  floor through the stored calibration. A robot outside the rig's arena, or a link without
  STATUS for 1 s, ends the repeat.
- *actuate*: joint targets, clamped to the robot's limits, streamed over the link at the
  command rate (:mod:`.command_stream`), checked against what the baud carries.
- *stop*: STOP three times (best effort: the robot's own watchdog stops it if none arrives).

:meth:`HwPlant.recording` gives the episode's frame times and marker positions, the commands
sent (time, sequence number, targets), the calibration and the link's counters.
"""

from __future__ import annotations

import contextlib
import math
import time
from typing import Any

import numpy as np

from allibot_cli.backends.hw.command_stream import CommandStream
from allibot_cli.backends.hw.operator import Operator
from allibot_cli.core.plant import EpisodeAbort, Observation, Plant
from allibot_cli.errors import BackendError, UsageError

STOP_TIMES = 3
HELLO_TIMEOUT_S = 2.0
# The robot counts as still when its centroid moved less than this over STILL_S.
STILL_M = 0.004
STILL_S = 0.4
START_TOLERANCE_M = 0.15  # how far from the start pose a returned robot may stand
READY_TIMEOUT_S = 120.0
READY_NOTE_S = 5.0  # repeat the "waiting" note this often
TICK_JITTER_FRACTION = 0.25
POLL_S = 0.001  # how often a wait for the next frame looks for it


class HwPlant(Plant):
    """See the module docstring. Built by :class:`~allibot_cli.backends.hw.HwBackend`."""

    def __init__(
        self,
        terrain: Any,
        *,
        serial: str,
        baud: int,
        source: str,
        operator: Operator,
        calibration: Any,  # FloorCalibration
        calibration_file: str | None,
        command_rate_hz: float,
        rig: Any,  # RigConfig
        ready_timeout_s: float = READY_TIMEOUT_S,
        log: Any = None,
    ):
        from allibot_cli.link.serial_link import SerialLink, check_command_rate
        from allibot_cli.vision.source import FrameGrabber
        from allibot_cli.vision.tracker import Tracker

        check_command_rate(baud, command_rate_hz)
        self._terrain = terrain
        self._course = terrain.course
        self._dt = 1.0 / terrain.evaluation.control_rate_hz
        self.operator = operator
        self.calibration = calibration
        self._calibration_file = calibration_file
        self._rig = rig
        self._source = source
        self._ready_timeout_s = ready_timeout_s
        self._log = log or (lambda text: None)
        self._closed = False
        self.link = SerialLink(serial, baud=baud, joint_map=self.joint_map)
        self.grabber = None
        try:
            self.link.open()
            self.robot_info = self.link.hello(timeout_s=HELLO_TIMEOUT_S)
            cam = rig.camera
            self.grabber = FrameGrabber(
                source, open_timeout_s=cam.open_timeout_s, read_timeout_s=cam.read_timeout_s
            )
            frame, _ = self.grabber.latest()
            size = (frame.shape[1], frame.shape[0])
            expected = (calibration.image_width_px, calibration.image_height_px)
            if size != expected:
                raise UsageError(
                    f"--source {source} gives {size[0]}x{size[1]} px frames but calibration "
                    f"{self._calibration_name()} was made for {expected[0]}x{expected[1]}; "
                    "calibrate at this resolution"
                )
        except BaseException:
            self.close()
            raise
        self.tracker = Tracker(calibration, rig, tuple(self._course.goal_xy_m))
        self.stream = CommandStream(self._send_targets, command_rate_hz)
        self._max_age_s = rig.camera.max_frame_age_s
        self._frames_used = 0
        self._last_frame_t: float | None = None
        self._tick_s: float | None = None
        self._frame_number: int | None = None
        self._t0: float | None = None
        self._reset_episode_log()

    # -- Plant --------------------------------------------------------------------------------

    def reset(self, seed: int) -> None:
        self._check_open()
        self._stop_robot()
        c = self._course
        where = (
            f"x={c.start_xy_m[0]:g} m, y={c.start_xy_m[1]:g} m, heading "
            f"{c.start_heading_deg:g} deg, facing the goal at ({c.goal_xy_m[0]:g}, "
            f"{c.goal_xy_m[1]:g})"
        )
        self.operator.put_back(where)
        self._wait_ready()
        self.robot_info = self.link.hello(timeout_s=HELLO_TIMEOUT_S)
        self.tracker.reset()
        self.stream.restart()
        self._seed = seed
        self._t0 = self._tick_s = None
        self._reset_episode_log()

    def observe(self) -> Observation:
        self._check_open()
        if self.link.link_lost():
            raise EpisodeAbort(
                "error",
                f"serial link lost: no STATUS from the robot for "
                f"{self.link.seconds_since_status():.1f} s",
            )
        got = self._fresh_frame(wait_s=1.5 * self._dt)
        now = time.monotonic()
        if got is None:
            if self._t0 is None:
                self._t0 = now
            self._record_frame(now, None, None, None, None)
            return Observation(now - self._t0, None, None)
        frame, t = got
        if self._t0 is None:
            self._t0 = t
        tracked = self.tracker.process(frame, t - self._t0)
        goal = tracked.goal_xy if tracked.goal_seen else None
        self._record_frame(t, tracked.front_xy, tracked.rear_xy, goal, self._frame_number)
        if tracked.robot_seen:
            self._check_arena(tracked.centroid_xy)
        return Observation(t - self._t0, tracked.front_xy, tracked.rear_xy, goal)

    def actuate(self, joint_targets_rad: np.ndarray) -> None:
        self._check_open()
        targets = self.joint_map.clamp(np.asarray(joint_targets_rad, dtype=float))
        self._cause_t = self._last_frame_t
        self.stream.submit(targets)

    def advance(self, dt_s: float) -> None:
        """Wait for the next tick: the next camera frame, ``dt_s`` after this tick's.

        The loop is paced by the camera, not by a clock of its own, so each frame is worked on
        the moment it arrives; :meth:`observe` waits for it. Here only the part of the period
        in which no frame is due is slept away (a quarter period is left for camera jitter).
        """
        self._check_open()
        tick = self._tick_s if self._tick_s is not None else time.monotonic()
        self.stream.wait_until(tick + (1.0 - TICK_JITTER_FRACTION) * dt_s)
        self._tick_s = tick + dt_s  # until observe() sees the frame that really opens it

    def stop(self) -> None:
        if self._closed:
            return
        self._stop_robot()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            with contextlib.suppress(Exception):  # a port that never opened, or failed
                self.link.send_stop(times=STOP_TIMES)
        finally:
            self.link.close()
            if self.grabber is not None:
                self.grabber.close()

    def recording(self) -> dict[str, Any]:
        link = self.link
        status = link.status
        t0 = self._t0 if self._t0 is not None else math.nan
        cmds = [(t, m) for t, m in link.sent if t >= self._episode_start_s]
        targets = [(t, m) for t, m in cmds if type(m).__name__ == "JointTargets"]
        stops = [(t, m) for t, m in cmds if type(m).__name__ == "Stop"]
        causes = self._causes
        cal = self.calibration
        return {
            "backend": "hw",
            "seed": getattr(self, "_seed", None),
            "serial": link.url,
            "baud": link.baud,
            "source": self._source,
            "operator": str(self.operator),
            "robot": self.robot_info.robot_name if self.robot_info else None,
            "command_rate_hz": self.stream.rate_hz,
            "control_rate_hz": 1.0 / self._dt,
            "calibration_id": cal.id,
            "calibration_file": self._calibration_file,
            "calibration": {
                "method": cal.method,
                "created_at": cal.created_at,
                "marker_height_m": cal.marker_height_m,
                "floor_error_mean_mm": cal.floor_error_mean_mm,
            },
            "t0_monotonic_s": t0,
            "frames": self._frames,
            "commands": {
                "t_s": [t - t0 for t, _ in targets],
                "seq": [m.seq for _, m in targets],
                "targets_cdeg": [list(m.targets_cdeg) for _, m in targets],
                "frame_t_s": [causes.get(m.seq) for _, m in targets],
            },
            "stops": {"t_s": [t - t0 for t, _ in stops], "seq": [m.seq for _, m in stops]},
            "link": {
                "frames_sent": link.frames_sent,
                "bytes_sent": link.bytes_sent,
                "statuses_received": link.statuses_received,
                "frames_rejected_by_host": link.frames_rejected,
                "robot_frames_accepted": status.frames_accepted if status else None,
                "robot_frames_ignored": status.frames_ignored if status else None,
                "robot_frames_rejected": status.frames_rejected if status else None,
                "robot_watchdog_trips": status.watchdog_trips if status else None,
                "battery_mv": status.battery_mv if status else None,
            },
        }

    # -- internals ----------------------------------------------------------------------------

    def _calibration_name(self) -> str:
        if self.calibration.id is not None:
            return f"#{self.calibration.id}"
        return self._calibration_file or "(given)"

    def _check_open(self) -> None:
        if self._closed:
            raise BackendError("this hardware plant has been closed")

    def _reset_episode_log(self) -> None:
        self._episode_start_s = time.monotonic()
        self._frames: dict[str, list[Any]] = {
            "t_s": [],
            "monotonic_s": [],
            "number": [],  # the frame's count in the camera stream (None: not known)
            "front_xy": [],
            "rear_xy": [],
            "goal_xy": [],
        }
        self._causes: dict[int, float | None] = {}
        self._cause_t: float | None = None

    def _record_frame(self, t: float, front, rear, goal, number: int | None) -> None:
        f = self._frames
        f["t_s"].append(t - self._t0)
        f["monotonic_s"].append(t)
        f["number"].append(number)
        for key, xy in (("front_xy", front), ("rear_xy", rear), ("goal_xy", goal)):
            f[key].append(None if xy is None else [float(xy[0]), float(xy[1])])

    def _send_targets(self, targets: np.ndarray) -> None:
        msg = self.link.send_joint_targets(targets)
        t0 = self._t0 if self._t0 is not None else 0.0
        cause, self._cause_t = self._cause_t, None  # only the first send answers the frame
        self._causes[msg.seq] = None if cause is None else cause - t0

    def _fresh_frame(self, wait_s: float) -> tuple[np.ndarray, float] | None:
        """The frame that opens this tick: one newer than the last used that arrived no earlier
        than half a period before the tick (waiting up to ``wait_s`` for it), else the newest
        one if it is young enough; None when the camera delivers nothing fresh (a dropout)."""
        from allibot_cli.vision.source import CameraError

        deadline = time.monotonic() + wait_s
        due = -math.inf if self._tick_s is None else self._tick_s - 0.5 * self._dt
        while time.monotonic() < deadline:
            count = self.grabber.frames_read
            if count > self._frames_used:
                try:
                    frame, t = self.grabber.latest(self._max_age_s)
                except CameraError:
                    return None
                if t >= due:
                    return self._use(frame, t, count)
            self.stream.service()  # the command stream keeps its rate while we wait
            time.sleep(POLL_S)
        count = self.grabber.frames_read
        try:
            frame, t = self.grabber.latest(self._max_age_s)
        except CameraError:
            return None
        return self._use(frame, t, count)

    def _use(self, frame: np.ndarray, t: float, count_before: int) -> tuple[np.ndarray, float]:
        count = self.grabber.frames_read
        # The frame's number in the stream, when no newer one came in while it was taken.
        self._frame_number = count if count == count_before else None
        self._frames_used = count
        self._last_frame_t = self._tick_s = t
        return frame, t

    def _check_arena(self, centroid: np.ndarray) -> None:
        arena = self._rig.arena
        x, y = float(centroid[0]), float(centroid[1])
        if not (arena.x_m[0] <= x <= arena.x_m[1] and arena.y_m[0] <= y <= arena.y_m[1]):
            raise EpisodeAbort(
                "lost_tracking",
                f"the robot left the arena at ({x:.2f}, {y:.2f}) m; the rig's arena is "
                f"x {list(arena.x_m)} m, y {list(arena.y_m)} m",
            )

    def _stop_robot(self) -> None:
        self.stream.restart()
        try:
            self.link.send_stop(times=STOP_TIMES)
        except Exception as exc:  # the robot's watchdog stops it; say so and carry on
            self._log(f"STOP could not be written ({exc}); the robot's watchdog will stop it")

    def _wait_ready(self) -> None:
        """Until both markers are seen, the robot is still, near the start, not at the goal."""
        start = np.asarray(self._course.start_xy_m, float)
        goal = np.asarray(self._course.goal_xy_m, float)
        history: list[tuple[float, np.ndarray]] = []
        began = time.monotonic()
        noted = began
        why = "the robot is not in view"
        while True:
            now = time.monotonic()
            if now - began > self._ready_timeout_s:
                raise EpisodeAbort(
                    "error",
                    f"the robot was not back at the start within "
                    f"{self._ready_timeout_s:g} s: {why}",
                )
            if now - noted > READY_NOTE_S:
                self._log(f"waiting for the robot: {why}")
                noted = now
            got = self._fresh_frame(wait_s=0.1)
            if got is None:
                why, history = "no fresh camera frame", []
                continue
            frame, t = got
            tracked = self.tracker.process(frame, t)
            if not tracked.robot_seen:
                why, history = "markers not seen", []
                continue
            c = tracked.centroid_xy
            history = [(ti, ci) for ti, ci in history if t - ti <= STILL_S] + [(t, c)]
            off = float(np.linalg.norm(c - start))
            if off > START_TOLERANCE_M:
                why = f"it is {off:.2f} m from the start (allowed {START_TOLERANCE_M:g} m)"
                continue
            if float(np.linalg.norm(c - goal)) <= self._course.acceptance_radius_m:
                why = "it is inside the goal circle"
                continue
            span = t - history[0][0]
            moved = max(float(np.linalg.norm(ci - c)) for _, ci in history)
            if span >= STILL_S * 0.9 and moved <= STILL_M:
                return
            why = "it is still moving"
