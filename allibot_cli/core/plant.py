"""The plant contract: what every backend (simulator, real rig, a third party's) provides.

The episode loop (:mod:`allibot_cli.core.episode`) is the only caller. A plant is used by one
thread at a time and is not shared between processes: each worker builds its own.

Lifecycle::

    plant = backend.create_plant(terrain, **options)
    for each repeat:
        plant.reset(seed)            # robot at the course start; noise drawn from seed
        loop: plant.observe(); plant.actuate(q); plant.advance(dt)
        plant.stop()                 # always, also after errors and Ctrl-C
    plant.close()

Units are SI: metres in the floor frame (x along the course, y left, z up), radians, seconds.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import Any

import numpy as np

from allibot_cli.errors import BackendError
from allibot_cli.robot import ALLI_BOT, JointMap


@dataclass(frozen=True)
class Observation:
    """What the overhead camera (or the simulator's stand-in for it) sees at one instant.

    ``front_xy`` is the red marker on the front body, ``rear_xy`` the green marker on the rear
    body, ``None`` when that marker is not seen. ``goal_xy`` is the goal marker when the plant
    sees one, else ``None`` (the loop then uses the course's goal). ``tilt_rad`` is the
    robot's (roll, pitch) where the plant can measure it, else ``None``.
    """

    time_s: float
    front_xy: np.ndarray | None
    rear_xy: np.ndarray | None
    goal_xy: np.ndarray | None = None
    tilt_rad: tuple[float, float] | None = None

    @property
    def markers_seen(self) -> bool:
        return self.front_xy is not None and self.rear_xy is not None


class EpisodeAbort(BackendError):
    """Raised by a plant to end the episode with a named outcome (e.g. ``lost_tracking``)."""

    def __init__(self, outcome: str, message: str):
        super().__init__(message)
        self.outcome = outcome


class Plant(abc.ABC):
    """A robot the episode loop can drive; see the module docstring for the lifecycle."""

    joint_map: JointMap = ALLI_BOT

    @abc.abstractmethod
    def reset(self, seed: int) -> None:
        """Put the robot at the course start and draw this repeat's randomness from ``seed``.

        A simulator teleports the robot (with the terrain's start-pose jitter); a real rig
        waits until the operator has put it back.
        """

    @abc.abstractmethod
    def observe(self) -> Observation:
        """The newest observation; ``time_s`` is seconds since :meth:`reset`."""

    @abc.abstractmethod
    def actuate(self, joint_targets_rad: np.ndarray) -> None:
        """Command the 12 servo targets (rad, allibot's joint order, servo sense).

        Implementations clamp to ``joint_map`` limits before anything reaches a motor.
        """

    @abc.abstractmethod
    def advance(self, dt_s: float) -> None:
        """Let ``dt_s`` seconds pass: step the physics, or wait for the next real-time tick."""

    @abc.abstractmethod
    def stop(self) -> None:
        """Bring the robot to rest (servos to the safe pose, or stepping halted). Idempotent."""

    @abc.abstractmethod
    def close(self) -> None:
        """Release every resource (physics client, serial port, camera). Idempotent."""

    def recording(self) -> dict[str, Any]:
        """Plant-specific data about the last episode to store with the run (may be empty)."""
        return {}


class Backend(abc.ABC):
    """A plugin that builds plants. Registered under the ``allibot.backends`` entry point.

    Built with no arguments; options (a serial port, a camera source) go to ``create_plant``.
    """

    name: str = ""
    description: str = ""

    @abc.abstractmethod
    def create_plant(self, terrain: Any, **options: Any) -> Plant:
        """A plant on ``terrain`` (a :class:`~allibot_cli.config.TerrainConfig`)."""
