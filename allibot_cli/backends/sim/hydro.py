"""Hydrodynamics of the swimming robot, applied to every link before every physics step.

Per link (all links at once, vectorised with numpy; PyBullet clears external forces after
each step, and a per-link Python loop costs several physics steps):

- buoyancy ``rho * V * f * g`` upwards at the centre of mass, ``f`` the submerged fraction of
  the link's box (its bottom-to-top span against the water surface);
- linear drag in the link frame, ``F_k = -c_k * L * f * v_k``: ``c_k`` per metre of link
  length, axial (along the link's long axis) much smaller than lateral and vertical, as for an
  elongated swimmer. This anisotropy is what turns a travelling body wave into thrust; with
  isotropic drag undulation goes nowhere;
- added mass on the lateral axis, ``F = -m_a * f * a_lat`` with ``m_a`` a fraction of the
  displaced water mass, ``a_lat`` from the change of lateral velocity over the last step;
- rotational drag: about the two axes across a link, what its lateral and vertical drag gives
  integrated along its length (``c L^3 / 12``); about its long axis, a roll damping per metre.

Leg links are thin next to the body, and linear drag scales with the width the flow meets, so
their coefficients are scaled by ``leg_drag_ratio``.

Explicit forces that depend on the current velocity overshoot when they would stop a link in
less than a step; every damping coefficient is therefore capped at half of ``m/dt`` (``I/dt``
for rotation) of the link it acts on, and the added mass at 0.8 of the link's own mass.
"""

from __future__ import annotations

import numpy as np

from allibot_cli.config.terrain import Water

GRAVITY_M_S2 = 9.81
DAMPING_CAP = 0.5
ADDED_MASS_CAP = 0.8


def _rotations(quats: np.ndarray) -> np.ndarray:
    """(n, 4) quaternions (x, y, z, w) -> (n, 3, 3) rotation matrices (link -> world)."""
    x, y, z, w = quats.T
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    r = np.empty((len(quats), 3, 3))
    r[:, 0, 0] = 1 - 2 * (yy + zz)
    r[:, 0, 1] = 2 * (xy - wz)
    r[:, 0, 2] = 2 * (xz + wy)
    r[:, 1, 0] = 2 * (xy + wz)
    r[:, 1, 1] = 1 - 2 * (xx + zz)
    r[:, 1, 2] = 2 * (yz - wx)
    r[:, 2, 0] = 2 * (xz - wy)
    r[:, 2, 1] = 2 * (yz + wx)
    r[:, 2, 2] = 1 - 2 * (xx + yy)
    return r


class Hydrodynamics:
    """Water forces on one multibody; call :meth:`apply` before every ``stepSimulation``.

    ``extents_m`` (n, 3) are the links' box sizes in their own frames, ``masses_kg`` (n,) and
    ``inertia_diag`` (n, 3) their masses and principal inertias, ``is_leg`` (n,) marks leg
    links. Row 0 is the base (link index -1), rows 1.. are links 0.. in order.
    """

    def __init__(
        self,
        pybullet,
        client_id: int,
        body_id: int,
        water: Water,
        extents_m: np.ndarray,
        masses_kg: np.ndarray,
        inertia_diag: np.ndarray,
        is_leg: np.ndarray,
        dt_s: float,
    ):
        self._p = pybullet
        self._cid = client_id
        self._body = body_id
        self._dt = dt_s
        self._surface = water.surface_height_m
        n = len(extents_m)
        self._n = n
        self._link_ids = list(range(n - 1))
        self._half = 0.5 * np.asarray(extents_m, dtype=float)
        long_axis = np.argmax(extents_m, axis=1)
        length = np.asarray(extents_m)[np.arange(n), long_axis]
        volume = np.prod(extents_m, axis=1)
        scale = np.where(is_leg, water.leg_drag_ratio, 1.0)

        # Per-length coefficient per link-frame axis: axial on the long axis, vertical on z
        # (unless z is the long axis), lateral on the remaining one(s).
        coef = np.empty((n, 3))
        for k in range(3):
            coef[:, k] = np.where(k == 2, water.drag_vertical_n_s_m2, water.drag_lateral_n_s_m2)
        coef[np.arange(n), long_axis] = water.drag_axial_n_s_m2
        lateral = np.ones((n, 3), dtype=bool)
        lateral[:, 2] = long_axis == 2  # z counts as lateral only across an upright link
        lateral[np.arange(n), long_axis] = False

        m = np.asarray(masses_kg, dtype=float)
        linear = coef * (length * scale)[:, None]
        self._linear = np.minimum(linear, DAMPING_CAP * m[:, None] / dt_s)

        # Rotation about axis k moves the link's long span across the other two axes.
        cross = np.zeros((n, 3))
        for k in range(3):
            others = [a for a in range(3) if a != k]
            c_perp = np.max(
                coef[:, others] * (np.asarray(others)[None, :] != long_axis[:, None]), axis=1
            )
            cross[:, k] = c_perp * length**3 / 12.0
        cross[np.arange(n), long_axis] = water.roll_drag_n_s * length
        rotational = cross * scale[:, None]
        self._rotational = np.minimum(rotational, DAMPING_CAP * inertia_diag / dt_s)

        added = water.added_mass_lateral * water.density_kg_m3 * volume
        self._added = np.where(lateral, np.minimum(added, ADDED_MASS_CAP * m)[:, None], 0.0)
        self._buoyancy = water.density_kg_m3 * volume * GRAVITY_M_S2
        self._prev_v_local: np.ndarray | None = None

    def reset(self) -> None:
        self._prev_v_local = None

    def _states(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        p, cid, body = self._p, self._cid, self._body
        base_pos, base_orn = p.getBasePositionAndOrientation(body, physicsClientId=cid)
        base_v, base_w = p.getBaseVelocity(body, physicsClientId=cid)
        states = p.getLinkStates(body, self._link_ids, computeLinkVelocity=1, physicsClientId=cid)
        pos = np.array([base_pos, *(s[0] for s in states)])
        orn = np.array([base_orn, *(s[1] for s in states)])
        vel = np.array([base_v, *(s[6] for s in states)])
        omega = np.array([base_w, *(s[7] for s in states)])
        return pos, orn, vel, omega

    def forces(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World-frame (positions, forces, torques), each (n, 3), for the current state."""
        pos, orn, vel, omega = self._states()
        rot = _rotations(orn)
        # Vertical half-span of each box in the world, for the submerged fraction.
        half_z = np.einsum("nk,nk->n", np.abs(rot[:, 2, :]), self._half)
        bottom = pos[:, 2] - half_z
        frac = np.clip((self._surface - bottom) / np.maximum(2.0 * half_z, 1e-9), 0.0, 1.0)

        v_local = np.einsum("nji,nj->ni", rot, vel)
        w_local = np.einsum("nji,nj->ni", rot, omega)
        f_local = -self._linear * v_local
        if self._prev_v_local is not None:
            f_local -= self._added * (v_local - self._prev_v_local) / self._dt
        self._prev_v_local = v_local
        f_local *= frac[:, None]
        force = np.einsum("nij,nj->ni", rot, f_local)
        force[:, 2] += self._buoyancy * frac
        torque = np.einsum("nij,nj->ni", rot, -self._rotational * w_local * frac[:, None])
        return pos, force, torque

    def apply(self) -> None:
        pos, force, torque = self.forces()
        p, cid, body = self._p, self._cid, self._body
        world = p.WORLD_FRAME
        pos_l, force_l, torque_l = pos.tolist(), force.tolist(), torque.tolist()
        for i in range(self._n):
            p.applyExternalForce(body, i - 1, force_l[i], pos_l[i], world, physicsClientId=cid)
            p.applyExternalTorque(body, i - 1, torque_l[i], world, physicsClientId=cid)
