"""Seeds in, same trajectory out; the terrain's noise model is what varies between seeds."""

from __future__ import annotations

import pytest

from allibot_cli.backends import load_backend
from allibot_cli.core.episode import run_episode
from allibot_cli.core.params import GaitParams
from tests.backends.terrains import variant

WALK = {"A_K": 30, "A_B": 20, "T": 2.5}


def run(terrain, seed, plant=None):
    own = plant is None
    plant = plant or load_backend("sim").create_plant(terrain)
    try:
        params = GaitParams.from_symbols(terrain.gait_point(WALK))
        return run_episode(plant, terrain, params, seed)
    finally:
        if own:
            plant.close()


@pytest.fixture(scope="module")
def short_course():
    return variant("slope+5", course={"timeout_s": 6})


@pytest.mark.slow
def test_same_seed_same_trajectory_bit_for_bit_even_after_other_repeats(short_course):
    plant = load_backend("sim").create_plant(short_course)
    try:
        first = run(short_course, 42, plant)
        run(short_course, 7, plant)  # another repeat in between must leave no trace
        again = run(short_course, 42, plant)
    finally:
        plant.close()
    fresh = run(short_course, 42)  # and a new plant (another worker) agrees too
    for other in (again, fresh):
        assert other.trajectory.max_deviation(first.trajectory) == 0.0
        assert other.speed_cm_s == first.speed_cm_s
        assert other.recording == first.recording
    assert first.seed == 42 and first.recording["seed"] == 42


@pytest.mark.slow
def test_another_seed_gives_another_trajectory_when_noise_is_on(short_course):
    a, b = run(short_course, 1), run(short_course, 2)
    assert a.trajectory.max_deviation(b.trajectory) > 1e-3
    assert a.recording["friction"] != b.recording["friction"]


@pytest.mark.slow
def test_without_noise_every_seed_runs_the_same_robot():
    quiet = variant(
        "flat-high-friction",
        course={"timeout_s": 4},
        noise={
            "start_position_m": 0.0,
            "start_heading_deg": 0.0,
            "friction_rel": 0.0,
            "marker_position_m": 0.0,
        },
    )
    a, b = run(quiet, 1), run(quiet, 2)
    assert a.trajectory.max_deviation(b.trajectory) == 0.0


@pytest.mark.slow
def test_command_latency_delays_the_robot():
    prompt = variant("flat-high-friction", course={"timeout_s": 4})
    late = variant("flat-high-friction", course={"timeout_s": 4}, noise={"command_latency_s": 0.1})
    a, b = run(prompt, 5), run(late, 5)
    assert b.recording["command_latency_steps"] == 24
    assert a.trajectory.max_deviation(b.trajectory) > 1e-3
