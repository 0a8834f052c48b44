"""The one episode loop, shared by every backend.

Each control tick: observe, test for arrival, compute the line-of-sight error and the PD
offsets, evaluate the gait and actuate, then let one tick pass. The plant is always told to
stop, whatever ends the episode.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

import numpy as np

from allibot_cli.core.gait import joint_angles
from allibot_cli.core.guidance import PDSteering, centroid, heading, los_error, wrap_angle
from allibot_cli.core.params import GaitParams
from allibot_cli.core.plant import EpisodeAbort, Plant

OUTCOMES = ("reached", "timeout", "fell", "lost_tracking", "aborted", "error")
# The PD sees the LOS error through a first-order low-pass of this time constant. Marker noise
# differentiated at the camera rate would otherwise make the D term shake the body and hips by
# several degrees every frame (enough to swim with A_B = 0 in simulation); 0.15 s is short
# next to a gait period of seconds, so the guidance keeps its bandwidth.
ERROR_FILTER_S = 0.15
# How long both markers may go unseen before the repeat is given up.
LOST_TRACKING_S = 0.3

TRAJECTORY_FIELDS = ("t_s", "x_m", "y_m", "heading_rad", "error_rad", "gamma_b_rad", "gamma_l_rad")


@dataclass
class Trajectory:
    """Per-tick samples; every field a 1-D float array of the same length."""

    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    heading_rad: np.ndarray
    error_rad: np.ndarray
    gamma_b_rad: np.ndarray
    gamma_l_rad: np.ndarray

    def to_dict(self) -> dict[str, list[float]]:
        return {name: getattr(self, name).tolist() for name in TRAJECTORY_FIELDS}

    @classmethod
    def from_dict(cls, data: dict[str, list[float]]) -> Trajectory:
        return cls(**{name: np.asarray(data[name], dtype=float) for name in TRAJECTORY_FIELDS})

    def max_deviation(self, other: Trajectory) -> float:
        """Largest absolute difference over every field; inf if the lengths differ."""
        if len(self.t_s) != len(other.t_s):
            return math.inf
        return max(
            float(np.max(np.abs(getattr(self, n) - getattr(other, n)), initial=0.0))
            for n in TRAJECTORY_FIELDS
        )


@dataclass
class EpisodeResult:
    outcome: str
    seed: int
    travel_time_s: float  # time to reach the goal, or elapsed time if it did not
    distance_m: float  # start centroid to goal
    progress_m: float  # how much closer to the goal the robot ended
    speed_cm_s: float
    trajectory: Trajectory
    started_at: datetime
    ended_at: datetime
    message: str = ""
    recording: dict[str, Any] = field(default_factory=dict)


class RepeatInterrupted(KeyboardInterrupt):
    """Ctrl-C during a repeat: the plant has been stopped; ``result`` is the aborted repeat."""

    def __init__(self, result: EpisodeResult):
        super().__init__("interrupted")
        self.result = result


def episode_speed_cm_s(outcome: str, distance_m: float, progress_m: float, time_s: float) -> float:
    """The objective's speed for one repeat (cm/s).

    ``reached``: the paper's ||x_o - x_g|| / T_tr. ``timeout`` and ``lost_tracking``: progress
    towards the goal over elapsed time (can be negative). ``fell``: 0, a gait that topples the
    robot is worth nothing. ``aborted`` and ``error``: NaN, the repeat is not a measurement.
    """
    if outcome == "reached":
        return 100.0 * distance_m / max(time_s, 1e-9)
    if outcome in ("timeout", "lost_tracking"):
        return 100.0 * progress_m / max(time_s, 1e-9)
    if outcome == "fell":
        return 0.0
    return math.nan


def run_episode(
    plant: Plant,
    terrain: Any,
    params: GaitParams,
    seed: int,
    *,
    on_tick: Callable[[float, float], None] | None = None,
) -> EpisodeResult:
    """One repeat from the course start until arrival, timeout, fall, loss or error.

    ``terrain`` is a :class:`~allibot_cli.config.TerrainConfig`; ``on_tick(t, distance_left)``
    is called every tick (progress bars). Ctrl-C stops the plant, then propagates.
    """
    course, guidance, evaluation = terrain.course, terrain.guidance, terrain.evaluation
    dt = 1.0 / evaluation.control_rate_hz
    fall_limit = math.radians(evaluation.fall_limit_deg)
    pd_body = PDSteering(guidance.kp_body, guidance.kd_body, math.radians(guidance.body_limit_deg))
    pd_legs = PDSteering(guidance.kp_legs, guidance.kd_legs, math.radians(guidance.legs_limit_deg))
    configured_goal = np.asarray(course.goal_xy_m, dtype=float)

    rows: list[tuple[float, ...]] = []
    started_at = datetime.now(UTC)
    outcome, message = "timeout", ""
    start_c: np.ndarray | None = None
    last_c: np.ndarray | None = None
    goal = configured_goal
    t = 0.0
    interrupted = False
    lost_since: float | None = None
    last_front = last_rear = None
    filtered_err: float | None = None
    alpha = dt / (ERROR_FILTER_S + dt)
    try:
        plant.reset(seed)
        while True:
            obs = plant.observe()
            t = obs.time_s
            if obs.goal_xy is not None:
                goal = np.asarray(obs.goal_xy, dtype=float)
            if obs.markers_seen:
                lost_since = None
                last_front, last_rear = obs.front_xy, obs.rear_xy
            else:
                lost_since = t if lost_since is None else lost_since
                if t - lost_since > LOST_TRACKING_S:
                    outcome = "lost_tracking"
                    message = f"markers not seen for more than {LOST_TRACKING_S * 1000:.0f} ms"
                    break
                if last_front is None or last_rear is None:
                    plant.advance(dt)  # not seen yet since reset: wait, do not walk blind
                    continue

            c = centroid(last_front, last_rear)
            if start_c is None:
                start_c = c
            last_c = c
            remaining = float(np.linalg.norm(goal - c))
            if remaining <= course.acceptance_radius_m:
                outcome = "reached"
                break
            if t >= course.timeout_s:
                outcome = "timeout"
                break
            if obs.tilt_rad is not None and max(abs(obs.tilt_rad[0]), abs(obs.tilt_rad[1])) > (
                fall_limit
            ):
                outcome = "fell"
                break

            err = los_error(last_front, last_rear, goal)
            if filtered_err is None:
                filtered_err = err
            else:
                filtered_err = wrap_angle(filtered_err + alpha * wrap_angle(err - filtered_err))
            gamma_b = pd_body(filtered_err, t)
            gamma_l = pd_legs(filtered_err, t)
            rows.append((t, c[0], c[1], heading(last_front, last_rear), err, gamma_b, gamma_l))
            plant.actuate(joint_angles(t, params, gamma_b, gamma_l, plant.joint_map))
            plant.advance(dt)
            if on_tick is not None:
                on_tick(t, remaining)
    except EpisodeAbort as exc:
        outcome, message = exc.outcome, str(exc)
    except KeyboardInterrupt:
        interrupted = True
        outcome, message = "aborted", "interrupted by the user"
    except Exception as exc:  # a plant failure ends this repeat, not the study
        outcome, message = "error", f"{type(exc).__name__}: {exc}"
    finally:
        _stop_quietly(plant)

    ended_at = datetime.now(UTC)
    if start_c is None:
        start_c = np.asarray(course.start_xy_m, dtype=float)
    if last_c is None:
        last_c = start_c
    distance = float(np.linalg.norm(goal - start_c))
    progress = distance - float(np.linalg.norm(goal - last_c))
    arr = np.asarray(rows, dtype=float).reshape(-1, len(TRAJECTORY_FIELDS))
    trajectory = Trajectory(*(arr[:, i].copy() for i in range(len(TRAJECTORY_FIELDS))))
    result = EpisodeResult(
        outcome=outcome,
        seed=seed,
        travel_time_s=t,
        distance_m=distance,
        progress_m=progress,
        speed_cm_s=episode_speed_cm_s(outcome, distance, progress, t),
        trajectory=trajectory,
        started_at=started_at,
        ended_at=ended_at,
        message=message,
        recording=plant.recording(),
    )
    if interrupted:
        raise RepeatInterrupted(result)
    return result


def _stop_quietly(plant: Plant) -> None:
    # stop() is idempotent; a second failure must not hide the first.
    for _ in range(2):
        try:
            plant.stop()
            return
        except Exception:
            time.sleep(0.01)
