"""The virtual Alli-bot: the firmware on a pty drives the simulated robot, in real time.

What the robot's servos are told (:meth:`SerialEmulator.servo_targets_rad`, the firmware's
clamped targets, or the safe pose after a STOP or a watchdog trip) is what the PyBullet robot
of the ``sim`` backend (:class:`~allibot_cli.backends.sim.plant.SimPlant`, through its public
``reset``/``actuate``/``advance``/``observe``) follows. A physics thread steps it so that
simulated time keeps up with the wall clock; when the machine is too busy to keep up, it
catches up in bursts of at most :data:`MAX_BURST_S` and drops the rest (time then runs slow
for the robot, and :attr:`VirtualAlliBot.dropped_s` says by how much) instead of running away.

Ground truth, for tests and the benchmark: the true marker positions of every physics chunk
(:meth:`pose`), and the robot's own record of each walk (:class:`Walk`: from the first targets
it follows until it stops), with its start, its arrival in the goal circle and its speed
measured on the wall clock. Times are ``time.monotonic()``, shared with the host on the same
machine.

Marker height: the markers sit on top of the torso links. The sim backend reads the marker
links' floor positions only, so the virtual camera draws the discs at the torso's resting
top height, :data:`MARKER_HEIGHT_M` (the true top bobs by about ±6 mm while walking, which
would move a marker's image by under 2 mm at the arena's edge).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from allibot_cli.emulator.faults import FaultSpec
from allibot_cli.emulator.firmware import FirmwareEvent
from allibot_cli.emulator.serial_emulator import SerialEmulator

PHYSICS_HZ = 240
CHUNK_S = 1.0 / 120  # physics is stepped in chunks this long, each with the newest targets
MAX_BURST_S = 0.1  # at most this much simulated time is made up in one go
APPROACH_WINDOW_S = 0.5
ARRIVAL_EXTRAPOLATION_M = 0.01


def marker_height_m() -> float:
    """Top of the torso at rest: hip height plus half the torso's height."""
    from allibot_cli.backends.sim import model

    torso = {b.name: b for b in model.BODY_LINKS}[model.FRONT_MARKER_LINK]
    return round(model.HIP_HEIGHT_M + torso.height_m / 2, 3)


@dataclass
class Walk:
    """One walk as the robot itself saw it: from following targets until it stopped."""

    start_s: float
    start_xy: tuple[float, float]
    goal_xy: tuple[float, float]
    distance_m: float
    arrived_s: float | None = None
    end_s: float | None = None
    end_xy: tuple[float, float] | None = None
    ended_by: str = ""  # "stop", "watchdog" or "" while walking
    arrival_extrapolated: bool = False
    approach: list[tuple[float, float]] = field(default_factory=list, repr=False)

    def track(self, t: float, distance_to_goal_m: float) -> None:
        self.approach = [(ti, d) for ti, d in self.approach if t - ti <= APPROACH_WINDOW_S]
        self.approach.append((t, distance_to_goal_m))

    def end(self, t: float, xy: tuple[float, float], why: str, radius_m: float) -> None:
        """Stopped at ``t``. A robot stopped just short of the goal circle (the host saw it
        arrive, through a camera that errs by a millimetre or two) gets the crossing time
        extrapolated from its approach speed, so the two speeds are comparable."""
        self.end_s, self.end_xy, self.ended_by = t, xy, why
        if self.arrived_s is not None or len(self.approach) < 5:
            return
        ts, ds = np.array(self.approach).T
        if ds[-1] - radius_m > ARRIVAL_EXTRAPOLATION_M:
            return
        slope = float(np.polyfit(ts - ts[-1], ds, 1)[0])
        if slope < 0:
            self.arrived_s = float(ts[-1] + (ds[-1] - radius_m) / -slope)
            self.arrival_extrapolated = True

    @property
    def speed_cm_s(self) -> float | None:
        """Start-to-goal distance over the time to the goal circle (the paper's speed)."""
        if self.arrived_s is None:
            return None
        return 100.0 * self.distance_m / max(self.arrived_s - self.start_s, 1e-9)

    def to_dict(self) -> dict[str, Any]:
        return {
            "start_s": self.start_s,
            "start_xy": list(self.start_xy),
            "goal_xy": list(self.goal_xy),
            "distance_m": self.distance_m,
            "arrived_s": self.arrived_s,
            "end_s": self.end_s,
            "end_xy": None if self.end_xy is None else list(self.end_xy),
            "ended_by": self.ended_by,
            "speed_cm_s": self.speed_cm_s,
            "arrival_extrapolated": self.arrival_extrapolated,
        }


@dataclass(frozen=True)
class RobotPose:
    """The true marker positions (floor frame, m) at wall time ``time_s`` (monotonic)."""

    time_s: float
    front_xy: np.ndarray
    rear_xy: np.ndarray

    @property
    def centroid_xy(self) -> np.ndarray:
        return 0.5 * (self.front_xy + self.rear_xy)


@dataclass
class PhysicsStats:
    chunks: int = 0
    steps: int = 0
    wall_s: float = 0.0
    dropped_s: float = 0.0
    resets: int = 0
    worst_chunk_ms: float = 0.0
    started_s: float = field(default_factory=time.monotonic)

    @property
    def real_time_factor(self) -> float:
        wall = time.monotonic() - self.started_s
        return self.steps / PHYSICS_HZ / wall if wall > 0 else 0.0


class VirtualAlliBot:
    """The firmware emulator plus the PyBullet robot it drives. Start, then close."""

    def __init__(
        self,
        terrain: Any,
        *,
        baud: int = 57600,
        faults: FaultSpec | None = None,
        seed: int = 0,
        link_path: str | Path | None = None,
        on_event: Callable[[FirmwareEvent], None] | None = None,
    ):
        from allibot_cli.backends.sim.plant import SimPlant

        self.terrain = terrain
        self.faults = faults or FaultSpec()
        self.seed = seed
        self.goal_xy = tuple(float(v) for v in terrain.course.goal_xy_m)
        self.acceptance_radius_m = float(terrain.course.acceptance_radius_m)
        self.marker_height_m = marker_height_m()
        # The camera measures the markers; the simulator's own marker noise and command
        # latency stand in for those and would count twice here.
        noise = terrain.noise.model_copy(
            update={"marker_position_m": 0.0, "command_latency_s": 0.0}
        )
        self._body = SimPlant(terrain.model_copy(update={"noise": noise}))
        self._on_event = on_event
        self._lock = threading.Lock()
        self._walks: list[Walk] = []
        self._pending: list[tuple[float, str]] = []  # firmware events not yet in a walk
        self._pending_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.stats = PhysicsStats()
        self._body.reset(self._reset_seed())
        self._pose = self._read_pose(time.monotonic())
        self.serial = SerialEmulator(
            baud=baud, faults=self.faults, seed=seed, link_path=link_path, on_event=self._event
        )

    # -- lifecycle ----------------------------------------------------------------------------

    @property
    def path(self) -> str:
        return self.serial.path

    def start(self) -> VirtualAlliBot:
        self.serial.start()
        self.stats.started_s = time.monotonic()
        self._thread = threading.Thread(target=self._run, name="virtual-allibot-physics")
        self._thread.daemon = True
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        self.serial.close()
        self._body.close()

    def __enter__(self) -> VirtualAlliBot:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    # -- what tests and the camera read -------------------------------------------------------

    def pose(self) -> RobotPose:
        with self._lock:
            return self._pose

    def walks(self) -> list[Walk]:
        with self._lock:
            return [Walk(**vars(w)) for w in self._walks]

    def events(self) -> list[FirmwareEvent]:
        return self.serial.events()

    @property
    def mode(self) -> str:
        return self.serial.firmware.mode

    def reset(self) -> None:
        """The operator puts the robot back at the start (the terrain's start pose and its
        placement jitter, drawn from the emulator's seed and the reset count)."""
        with self._lock:
            self.stats.resets += 1
            self._body.reset(self._reset_seed())
            self._pose = self._read_pose(time.monotonic())

    def _reset_seed(self) -> int:
        return int(np.random.SeedSequence([self.seed, self.stats.resets]).generate_state(1)[0])

    # -- the physics thread -------------------------------------------------------------------

    def _event(self, event: FirmwareEvent) -> None:
        # Called from the serial thread; the physics thread turns these into walks.
        at = self.serial.boot_s + event.time_s
        if event.kind == "targets" and event.detail == "following":
            with self._pending_lock:
                self._pending.append((at, "start"))
        elif event.kind in ("stop", "watchdog"):
            with self._pending_lock:
                self._pending.append((at, event.kind))
        if self._on_event is not None:
            self._on_event(event)

    def _read_pose(self, now: float) -> RobotPose:
        obs = self._body.observe()
        return RobotPose(now, np.asarray(obs.front_xy, float), np.asarray(obs.rear_xy, float))

    def _run(self) -> None:
        last = time.monotonic()
        owed_steps = 0.0
        due = last
        while not self._stop.is_set():
            now = time.monotonic()
            owed_steps += (now - last) * PHYSICS_HZ
            last = now
            n = int(owed_steps)
            burst = round(MAX_BURST_S * PHYSICS_HZ)
            if n > burst:
                self.stats.dropped_s += (n - burst) / PHYSICS_HZ
                owed_steps -= n - burst
                n = burst
            if n > 0:
                owed_steps -= n
                t0 = time.perf_counter()
                with self._lock:
                    self._body.actuate(self.serial.servo_targets_rad())
                    self._body.advance(n / PHYSICS_HZ)
                    self._pose = self._read_pose(time.monotonic())
                    self._track_walk(self._pose)
                self.stats.steps += n
                self.stats.chunks += 1
                self.stats.worst_chunk_ms = max(
                    self.stats.worst_chunk_ms, 1000 * (time.perf_counter() - t0)
                )
            due += CHUNK_S
            wait = due - time.monotonic()
            if wait > 0:
                self._stop.wait(wait)
            else:
                due = time.monotonic()

    def _track_walk(self, pose: RobotPose) -> None:
        with self._pending_lock:
            pending, self._pending = self._pending, []
        c = pose.centroid_xy
        xy = (float(c[0]), float(c[1]))
        walk = self._walks[-1] if self._walks and self._walks[-1].end_s is None else None
        for at, kind in pending:
            if kind == "start":
                if walk is not None:
                    walk.end(at, xy, "restarted", self.acceptance_radius_m)
                walk = Walk(at, xy, self.goal_xy, math.dist(xy, self.goal_xy))
                self._walks.append(walk)
            elif walk is not None:
                walk.end(at, xy, kind, self.acceptance_radius_m)
                walk = None
        if walk is not None and walk.arrived_s is None:
            d = math.dist(xy, self.goal_xy)
            walk.track(pose.time_s, d)
            if d <= self.acceptance_radius_m:
                walk.arrived_s = pose.time_s
