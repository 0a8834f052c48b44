"""The ground under the simulated robot: a plane, or a seeded rough heightfield; the slope.

The floor frame is the physics frame (x along the course, y left, z normal to the floor). A
slope is a uniform incline, so it is modelled exactly by tilting gravity: for ``slope_deg > 0``
gravity gets a component along -x and the course climbs along +x. The overhead camera's view
of a 5 degree incline differs from the floor frame by cos(5 deg), 0.4 %, which is ignored.

Friction: PyBullet multiplies the two bodies' coefficients in a contact, so the ground keeps
1.0 (the paper's simulation value) and the terrain's coefficient goes on the robot's links.
"""

from __future__ import annotations

import math

import numpy as np

from allibot_cli.config.terrain import Surface

GROUND_FRICTION = 1.0
GRAVITY_M_S2 = 9.81
# Heightfield extent around the course (m) and its cell size: wide enough for a 45 degree goal.
FIELD_X_M = (-1.0, 2.5)
FIELD_Y_M = (-1.5, 1.5)
FIELD_CELL_M = 0.02


def gravity_vector(slope_deg: float) -> tuple[float, float, float]:
    s = math.radians(slope_deg)
    return (-GRAVITY_M_S2 * math.sin(s), 0.0, -GRAVITY_M_S2 * math.cos(s))


def roughness_heights(surface: Surface) -> np.ndarray:
    """Heights (m), shape (rows along x, columns along y), zero mean; from the terrain's seed."""
    from scipy.ndimage import gaussian_filter

    rough = surface.roughness
    nx = round((FIELD_X_M[1] - FIELD_X_M[0]) / FIELD_CELL_M) + 1
    ny = round((FIELD_Y_M[1] - FIELD_Y_M[0]) / FIELD_CELL_M) + 1
    rng = np.random.default_rng(rough.seed)
    noise = rng.standard_normal((nx, ny))
    smooth = gaussian_filter(noise, sigma=0.5 * rough.bump_size_m / FIELD_CELL_M, mode="wrap")
    smooth -= smooth.mean()
    std = float(smooth.std())
    return smooth * (0.5 * rough.bump_height_m / std) if std > 0 else smooth


class Ground:
    """Builds the ground into a physics client after every ``resetSimulation``."""

    def __init__(self, surface: Surface):
        self.surface = surface
        self._heights = roughness_heights(surface) if surface.roughness.bump_height_m > 0 else None

    def max_height_near(self, x: float, y: float, radius_m: float) -> float:
        """Highest ground within a square of half-side ``radius_m`` around (x, y); 0 on a plane."""
        if self._heights is None:
            return 0.0
        i0, j0 = (
            round((v - lo - radius_m) / FIELD_CELL_M)
            for v, lo in ((x, FIELD_X_M[0]), (y, FIELD_Y_M[0]))
        )
        n = round(2 * radius_m / FIELD_CELL_M) + 1
        patch = self._heights[max(i0, 0) : max(i0 + n, 1), max(j0, 0) : max(j0 + n, 1)]
        return float(patch.max()) if patch.size else 0.0

    def build(self, p, cid: int) -> int:
        p.setGravity(*gravity_vector(self.surface.slope_deg), physicsClientId=cid)
        if self._heights is None:
            shape = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
            ground = p.createMultiBody(0, shape, physicsClientId=cid)
        else:
            h = self._heights
            nx, ny = h.shape
            # PyBullet indexes heightfield data as x + y * numHeightfieldRows.
            data = h.T.reshape(-1).tolist()
            shape = p.createCollisionShape(
                p.GEOM_HEIGHTFIELD,
                meshScale=[FIELD_CELL_M, FIELD_CELL_M, 1.0],
                heightfieldData=data,
                numHeightfieldRows=nx,
                numHeightfieldColumns=ny,
                physicsClientId=cid,
            )
            # The field is re-centred on (min + max) / 2 of its heights and of its extent.
            centre = (
                0.5 * (FIELD_X_M[0] + FIELD_X_M[1]),
                0.5 * (FIELD_Y_M[0] + FIELD_Y_M[1]),
                0.5 * (float(h.min()) + float(h.max())),
            )
            ground = p.createMultiBody(0, shape, basePosition=centre, physicsClientId=cid)
        p.changeDynamics(
            ground, -1, lateralFriction=GROUND_FRICTION, restitution=0.0, physicsClientId=cid
        )
        return ground
