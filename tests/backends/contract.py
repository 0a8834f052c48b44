"""The backend contract: one reusable suite every plant must pass (sim now, hw later).

Use it by subclassing :class:`PlantContract` in a test module and providing two fixtures::

    class TestMyPlant(PlantContract):
        @pytest.fixture
        def terrain(self):
            return load_terrain("flat-high-friction")

        @pytest.fixture
        def plant(self, terrain):
            plant = my_backend.create_plant(terrain)
            yield plant
            plant.close()

A backend that cannot replay a seed (a real rig) sets ``replays_seeds = False``; one whose
robot does not move under the gait (a bench emulator) sets ``walks = False``; one whose clock
is the wall clock may run late on a busy machine and sets ``late_ticks_allowed`` (how many
control ticks late ten ticks may end; a simulator's clock is exact).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from allibot_cli.core.gait import joint_angles
from allibot_cli.core.guidance import centroid, heading
from allibot_cli.core.params import GaitParams
from allibot_cli.core.plant import Observation, Plant
from allibot_cli.errors import BackendError
from allibot_cli.robot import N_JOINTS

# A mid-range trot: the contract only needs it to move the robot.
CONTRACT_GAIT = {"A_H": 30.0, "A_K": 30.0, "A_B": 20.0, "T": 2.5, "N_dphi": 1.0}


def _trot(plant: Plant, terrain, seconds: float) -> list[Observation]:
    params = GaitParams.from_symbols(CONTRACT_GAIT)
    dt = 1.0 / terrain.evaluation.control_rate_hz
    seen = []
    for _ in range(round(seconds / dt)):
        obs = plant.observe()
        seen.append(obs)
        plant.actuate(joint_angles(obs.time_s, params, 0.0, 0.0, plant.joint_map))
        plant.advance(dt)
    seen.append(plant.observe())
    return seen


class PlantContract:
    replays_seeds = True
    walks = True
    late_ticks_allowed = 0.5

    @pytest.fixture
    def terrain(self):
        raise NotImplementedError("a contract test module provides the terrain fixture")

    @pytest.fixture
    def plant(self, terrain):
        raise NotImplementedError("a contract test module provides the plant fixture")

    def test_reset_puts_the_robot_at_the_course_start(self, plant, terrain):
        plant.reset(7)
        obs = plant.observe()
        assert obs.markers_seen
        start = np.asarray(terrain.course.start_xy_m)
        tolerance = 0.02 + 4 * (terrain.noise.start_position_m + terrain.noise.marker_position_m)
        assert np.linalg.norm(centroid(obs.front_xy, obs.rear_xy) - start) < tolerance
        # The red marker is ahead of the green one along the start heading.
        h = heading(obs.front_xy, obs.rear_xy)
        expected = math.radians(terrain.course.start_heading_deg)
        assert abs(h - expected) < math.radians(5 + 4 * terrain.noise.start_heading_deg)
        assert obs.time_s == pytest.approx(0.0, abs=1e-9)

    def test_the_clock_advances_by_control_ticks(self, plant, terrain):
        plant.reset(1)
        dt = 1.0 / terrain.evaluation.control_rate_hz
        t0 = plant.observe().time_s
        for _ in range(10):
            plant.actuate(np.zeros(N_JOINTS))
            plant.advance(dt)
        elapsed = plant.observe().time_s - t0
        assert 9.5 * dt <= elapsed <= (10 + self.late_ticks_allowed) * dt, elapsed / dt

    def test_the_trot_walks_the_robot_head_first(self, plant, terrain):
        if not self.walks:
            pytest.skip("this plant's robot does not move")
        plant.reset(3)
        seen = _trot(plant, terrain, 4 * CONTRACT_GAIT["T"])
        first, last = seen[0], seen[-1]
        h0 = heading(first.front_xy, first.rear_xy)
        moved = centroid(last.front_xy, last.rear_xy) - centroid(first.front_xy, first.rear_xy)
        along = moved @ np.array([math.cos(h0), math.sin(h0)])
        assert along > 0.10, f"moved {moved} m along heading {math.degrees(h0):.0f} deg"

    def test_out_of_limit_targets_are_clamped_not_refused(self, plant, terrain):
        plant.reset(1)
        plant.actuate(np.full(N_JOINTS, 10.0))  # 573 deg on every joint
        plant.advance(1.0 / terrain.evaluation.control_rate_hz)
        obs = plant.observe()
        assert obs.markers_seen
        if obs.tilt_rad is not None:
            limit = math.radians(terrain.evaluation.fall_limit_deg)
            assert max(abs(obs.tilt_rad[0]), abs(obs.tilt_rad[1])) < limit

    def test_the_same_seed_replays_the_same_observations(self, plant, terrain):
        if not self.replays_seeds:
            pytest.skip("this plant cannot replay a seed")
        runs = []
        for _ in range(2):
            plant.reset(11)
            runs.append(_trot(plant, terrain, 1.0))
        for a, b in zip(*runs, strict=True):
            assert a.time_s == b.time_s
            np.testing.assert_array_equal(a.front_xy, b.front_xy)
            np.testing.assert_array_equal(a.rear_xy, b.rear_xy)

    def test_stop_and_close_are_idempotent_and_close_is_final(self, plant, terrain):
        plant.reset(1)
        plant.advance(1.0 / terrain.evaluation.control_rate_hz)
        plant.stop()
        plant.stop()
        plant.close()
        plant.close()
        with pytest.raises(BackendError):
            plant.reset(1)
