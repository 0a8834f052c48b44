import math

import numpy as np
import pytest

from allibot_cli.core.guidance import PDSteering, heading, los_error, wrap_angle

REAR, FRONT = np.array([0.0, 0.0]), np.array([0.2, 0.0])  # robot at the origin facing +x


@pytest.mark.parametrize(
    ("goal", "expected"),
    [
        ((2.0, 0.0), 0.0),  # ahead
        ((0.1, 2.0), math.pi / 2),  # left
        ((0.1, -2.0), -math.pi / 2),  # right
        ((-2.0, 0.0), math.pi),  # behind: +pi, not -pi
    ],
)
def test_los_error_cases(goal, expected):
    assert los_error(FRONT, REAR, np.array(goal)) == pytest.approx(expected, abs=1e-9)


def test_los_error_across_the_seam():
    # Facing -x (heading pi); goal slightly to the robot's left is at bearing just below -pi.
    front, rear = np.array([-0.2, 0.0]), np.array([0.0, 0.0])
    assert heading(front, rear) == pytest.approx(math.pi)
    e = los_error(front, rear, np.array([-3.0, -0.1]))
    assert 0 < e < 0.1  # goal is to the left of the robot, small positive error
    e = los_error(front, rear, np.array([-3.0, 0.1]))
    assert -0.1 < e < 0


def test_wrap_range():
    a = np.linspace(-20, 20, 10001)
    w = wrap_angle(a)
    assert np.all(w > -math.pi) and np.all(w <= math.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-9)


def test_pd_no_derivative_kick_on_first_sample():
    pd = PDSteering(kp=0.85, kd=0.2, limit_rad=1.0)
    assert pd(0.5, 0.0) == pytest.approx(0.425)


def test_pd_derivative_and_limit():
    pd = PDSteering(kp=1.0, kd=0.1, limit_rad=0.3)
    pd(0.0, 0.0)
    assert pd(0.1, 0.1) == pytest.approx(0.1 + 0.1 * 1.0)
    assert pd(2.0, 0.2) == pytest.approx(0.3)  # saturated
    assert pd(-0.5, 0.3) == pytest.approx(-0.3)


def test_pd_derivative_across_seam_is_small():
    pd = PDSteering(kp=0.0, kd=1.0, limit_rad=10.0)
    pd(math.pi - 0.01, 0.0)
    # The error crosses the seam by 0.02 rad in 0.1 s: rate 0.2 rad/s, not ~ -62.
    assert pd(-math.pi + 0.01, 0.1) == pytest.approx(0.2, abs=1e-6)
