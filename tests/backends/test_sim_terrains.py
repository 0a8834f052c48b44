"""What a user of the simulator notices on each terrain (the issue's done-when list)."""

from __future__ import annotations

import numpy as np
import pytest

from allibot_cli.backends import load_backend
from allibot_cli.core.episode import run_episode
from allibot_cli.core.objective import evaluate_point, repeat_seed
from allibot_cli.core.params import GaitParams
from tests.backends.terrains import variant

# A mid-range land gait (within every land terrain's bounds) that steers well.
WALK = {"A_K": 30, "A_B": 20, "T": 2.5}
SWIM = {"A_B": 30, "T": 2.0}


def episode(terrain, point, seed=1):
    plant = load_backend("sim").create_plant(terrain)
    try:
        return run_episode(plant, terrain, GaitParams.from_symbols(terrain.gait_point(point)), seed)
    finally:
        plant.close()


def mean_speed(terrain, point, repeats=3):
    plant = load_backend("sim").create_plant(terrain)
    try:
        seeds = [repeat_seed(0, 0, k) for k in range(repeats)]
        return evaluate_point(plant, terrain, terrain.gait_point(point), seeds).mean_speed_cm_s
    finally:
        plant.close()


@pytest.mark.slow
def test_flat_goal_straight_ahead_is_reached():
    result = episode(variant("flat-high-friction"), WALK)
    assert result.outcome == "reached", result
    assert result.travel_time_s < 60
    assert result.speed_cm_s > 1.0


@pytest.mark.slow
@pytest.mark.parametrize("side", [1, -1], ids=["left", "right"])
def test_flat_goal_45_degrees_off_axis_is_reached(side):
    terrain = variant("flat-high-friction", course={"goal_xy_m": [0.7071, side * 0.7071]})
    result = episode(terrain, WALK)
    assert result.outcome == "reached", (result.outcome, result.progress_m)
    # It got there by turning towards the goal, not by luck: the heading followed the goal.
    tr = result.trajectory
    late = tr.heading_rad[len(tr.heading_rad) // 2 :]
    assert side * np.median(late) > np.radians(15)


@pytest.mark.slow
def test_swimming_undulation_propels_and_stillness_does_not():
    terrain = variant("swim", course={"timeout_s": 20})
    swims = episode(terrain, SWIM)
    assert swims.outcome == "reached" or swims.progress_m >= 0.3, swims.progress_m
    still = episode(terrain, {**SWIM, "A_B": 0})
    assert still.outcome == "timeout"
    assert abs(still.progress_m) < 0.05, still.progress_m


@pytest.mark.slow
def test_swimming_needs_anisotropic_drag():
    isotropic = variant(
        "swim",
        course={"timeout_s": 20},
        water={
            "drag_axial_n_s_m2": 40.0,
            "drag_lateral_n_s_m2": 40.0,
            "drag_vertical_n_s_m2": 40.0,
        },
    )
    result = episode(isotropic, SWIM)
    assert abs(result.progress_m) < 0.05, result.progress_m


@pytest.mark.slow
def test_uphill_is_slower_than_downhill():
    # Mean of three repeats, as the tuner scores a point: one repeat's heading wander on the
    # rough board can hide the slope.
    up = mean_speed(variant("slope+5"), WALK)
    down = mean_speed(variant("slope-5"), WALK)
    assert 0 < up < down


@pytest.mark.slow
def test_low_friction_is_slower_than_high_friction():
    # On the slippery floor the feet cannot hold the yaw of the body wave nor the steering's
    # push, and the robot wanders; on the rubber mat they do.
    low = mean_speed(variant("flat-low-friction"), WALK)
    high = mean_speed(variant("flat-high-friction"), WALK)
    assert low < high
