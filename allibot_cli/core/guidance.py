"""Line-of-sight guidance and the PD steering law (paper, section on guidance and control).

Pure functions of marker positions on the floor (m, floor frame: x along the course, y left).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


def wrap_angle(a: float | np.ndarray) -> float | np.ndarray:
    """Wrap to (-pi, pi]."""
    w = np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2.0 * np.pi)
    return float(w) if np.ndim(w) == 0 else w


def heading(front_xy: np.ndarray, rear_xy: np.ndarray) -> float:
    """Robot heading: the angle of the vector from the rear marker to the front marker."""
    return math.atan2(front_xy[1] - rear_xy[1], front_xy[0] - rear_xy[0])


def centroid(front_xy: np.ndarray, rear_xy: np.ndarray) -> np.ndarray:
    return 0.5 * (np.asarray(front_xy, dtype=float) + np.asarray(rear_xy, dtype=float))


def los_error(front_xy: np.ndarray, rear_xy: np.ndarray, goal_xy: np.ndarray) -> float:
    """e = goal bearing - heading, wrapped to (-pi, pi]; positive means the goal is to the left."""
    c = centroid(front_xy, rear_xy)
    bearing = math.atan2(goal_xy[1] - c[1], goal_xy[0] - c[0])
    return wrap_angle(bearing - heading(front_xy, rear_xy))


@dataclass
class PDSteering:
    """gamma = K_p e + K_d de/dt, saturated at +-limit; one instance per offset.

    The derivative is zero on the first sample (no kick) and uses the wrapped difference of
    successive errors, so crossing the +-pi seam does not produce a spike.
    """

    kp: float
    kd: float
    limit_rad: float
    _last_error: float | None = field(default=None, init=False)
    _last_time: float | None = field(default=None, init=False)

    def reset(self) -> None:
        self._last_error = None
        self._last_time = None

    def __call__(self, error_rad: float, time_s: float) -> float:
        rate = 0.0
        if self._last_error is not None and self._last_time is not None:
            dt = time_s - self._last_time
            if dt > 0.0:
                rate = wrap_angle(error_rad - self._last_error) / dt
        self._last_error = error_rad
        self._last_time = time_s
        out = self.kp * error_rad + self.kd * rate
        return float(np.clip(out, -self.limit_rad, self.limit_rad))
