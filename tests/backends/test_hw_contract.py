"""The backend contract (tests/backends/contract.py) on the hw plant, against the virtual
Alli-bot: a real pty, a real HTTP camera stream, the PyBullet robot walking in real time."""

from __future__ import annotations

import sys

import pytest

from allibot_cli.backends import load_backend
from allibot_cli.config import load_terrain
from tests.backends.contract import PlantContract
from tests.emulator.rig import InProcessEmulator

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def emulator():
    emu = InProcessEmulator(load_terrain("flat-high-friction"), seed=2)
    yield emu
    emu.close()


class TestHwPlantOnTheEmulator(PlantContract):
    replays_seeds = False  # a real robot in real time never replays a run bit for bit

    @pytest.fixture
    def terrain(self):
        return load_terrain("flat-high-friction")

    @pytest.fixture
    def plant(self, terrain, emulator):
        reset = (
            f'{sys.executable} -c "import urllib.request as u; '
            f"u.urlopen(u.Request('{emulator.base_url}/reset', method='POST'))\""
        )
        plant = load_backend("hw").create_plant(
            terrain,
            serial=emulator.robot.path,
            source=emulator.server.url,
            operator=f"command:{reset}",
            calibration=emulator.calibration.model_dump(mode="json"),
        )
        yield plant
        plant.close()
