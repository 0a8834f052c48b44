"""The ``sim`` backend: Alli-bot in PyBullet on every terrain (land, slopes, water).

``SimBackend().create_plant(terrain, urdf=PATH, joint_map=PATH)`` builds a
:class:`~allibot_cli.backends.sim.plant.SimPlant`; both options are optional and go together
(a user's own robot). PyBullet is imported only when a plant is built.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from allibot_cli.core.plant import Backend, Plant
from allibot_cli.errors import UsageError

__all__ = ["SimBackend"]

OPTIONS = ("urdf", "joint_map")


class SimBackend(Backend):
    name = "sim"
    description = "PyBullet simulation of Alli-bot (DIRECT mode, 240 Hz physics)"

    def create_plant(self, terrain: Any, **options: Any) -> Plant:
        from allibot_cli.backends.sim.joint_map import load_joint_map
        from allibot_cli.backends.sim.plant import SimPlant

        unknown = sorted(set(options) - set(OPTIONS))
        if unknown:
            raise UsageError(
                f"sim backend: unknown option {unknown[0]!r}; allowed: {', '.join(OPTIONS)}"
            )
        urdf, joint_map = options.get("urdf"), options.get("joint_map")
        if (urdf is None) != (joint_map is None):
            raise UsageError(
                "sim backend: urdf and joint_map go together (a URDF needs a joint map "
                "naming its joints and marker links)"
            )
        if urdf is None:
            return SimPlant(terrain)
        urdf_path = Path(urdf)
        if not urdf_path.is_file():
            raise UsageError(f"sim backend: URDF {urdf_path} does not exist")
        return SimPlant(terrain, load_joint_map(Path(joint_map), urdf_path))
