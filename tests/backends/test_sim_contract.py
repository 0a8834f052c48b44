"""The backend contract on the simulator, on land and in water."""

from __future__ import annotations

import pytest

from allibot_cli.backends import load_backend
from allibot_cli.config import load_terrain
from tests.backends.contract import PlantContract


class TestSimPlantOnLand(PlantContract):
    @pytest.fixture
    def terrain(self):
        return load_terrain("flat-high-friction")

    @pytest.fixture
    def plant(self, terrain):
        plant = load_backend("sim").create_plant(terrain)
        yield plant
        plant.close()


class TestSimPlantOnRoughSlope(TestSimPlantOnLand):
    @pytest.fixture
    def terrain(self):
        return load_terrain("slope-5")


class TestSimPlantInWater(TestSimPlantOnLand):
    walks = False  # the trot's legs do not swim; the swimming tests are in test_sim_terrains

    @pytest.fixture
    def terrain(self):
        return load_terrain("swim")
