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
  integrated along its length (``c L^3 / 12``); about its long axis, a roll damping per metre
  (body links only: on the thin, short legs it is negligible).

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


def _quaternion_map() -> tuple[np.ndarray, np.ndarray]:
    """Constants with R.flat = C + (q q^T).flat @ M for unit quaternions q = (x, y, z, w)."""
    x, y, z, w = range(4)
    m = np.zeros((4, 4, 9))
    c = np.zeros(9)
    c[[0, 4, 8]] = 1.0
    # (row-major entry of R, [(sign, a, b) for 2 * sign * q_a * q_b])
    terms = {
        0: [(-1, y, y), (-1, z, z)], 1: [(1, x, y), (-1, w, z)], 2: [(1, x, z), (1, w, y)],
        3: [(1, x, y), (1, w, z)], 4: [(-1, x, x), (-1, z, z)], 5: [(1, y, z), (-1, w, x)],
        6: [(1, x, z), (-1, w, y)], 7: [(1, y, z), (1, w, x)], 8: [(-1, x, x), (-1, y, y)],
    }  # fmt: skip
    for entry, products in terms.items():
        for sign, a, b in products:
            m[a, b, entry] += 2.0 * sign
    return c, m.reshape(16, 9)


_R_CONST, _R_MAP = _quaternion_map()


def _rotations(quats: np.ndarray) -> np.ndarray:
    """(n, 4) quaternions (x, y, z, w) -> (n, 3, 3) rotation matrices (link -> world)."""
    outer = (quats[:, :, None] * quats[:, None, :]).reshape(len(quats), 16)
    return (_R_CONST + outer @ _R_MAP).reshape(len(quats), 3, 3)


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
        self._half = np.maximum(0.5 * np.asarray(extents_m, dtype=float), 1e-4)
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
        # -(linear drag, rotational drag) per link and axis, and -(added mass / dt) on the
        # linear rows, laid out like the (n, 2, 3) rows of (v, w) in the link frame.
        self._damping = -np.stack([self._linear, self._rotational], axis=1)
        self._added = np.stack([-self._added / dt_s, np.zeros((n, 3))], axis=1)
        self._prev_local: np.ndarray | None = None
        # Rotational drag of the thin legs is negligible (scaled by leg_drag_ratio and by
        # their short length cubed); applying it would cost a call per leg link per step.
        self._torqued = [i for i in range(n) if not is_leg[i]]

    def reset(self) -> None:
        self._prev_local = None

    def _states(self) -> np.ndarray:
        """(n, 13): position, quaternion, linear and angular velocity of every link."""
        p, cid, body = self._p, self._cid, self._body
        base_pos, base_orn = p.getBasePositionAndOrientation(body, cid)
        base_v, base_w = p.getBaseVelocity(body, cid)
        # One call for every link; positional: computeLinkVelocity=1, no forward kinematics
        # (the poses are those of the last step, which is what the step about to run needs).
        links = p.getLinkStates(body, self._link_ids, 1, 0, cid)
        rows = [base_pos + base_orn + base_v + base_w]
        rows += [s[0] + s[1] + s[6] + s[7] for s in links]
        return np.array(rows)

    def forces(self) -> np.ndarray:
        """(n, 9) world-frame rows: application point, force, torque, for the current state."""
        state = self._states()
        rot = _rotations(state[:, 3:7])
        # Vertical half-span of each box in the world, for the submerged fraction.
        half_z = (np.abs(rot[:, 2, :]) * self._half).sum(axis=1)
        frac = np.minimum(np.maximum((self._surface - state[:, 2] + half_z) / (2 * half_z), 0), 1)

        # Linear and angular velocity into the link frames at once: rows (v, w) times R.
        local = np.matmul(state[:, 7:13].reshape(self._n, 2, 3), rot)
        loads = self._damping * local
        if self._prev_local is not None:
            loads += self._added * (local - self._prev_local)
        self._prev_local = local
        loads *= frac[:, None, None]
        out = np.empty((self._n, 9))
        out[:, 0:3] = state[:, 0:3]
        out[:, 3:9] = np.matmul(rot, loads.transpose(0, 2, 1)).transpose(0, 2, 1).reshape(-1, 6)
        out[:, 5] += self._buoyancy * frac
        return out

    def apply(self) -> None:
        rows = self.forces().tolist()
        p, cid, body, frame = self._p, self._cid, self._body, self._p.WORLD_FRAME
        # Positional arguments: keyword parsing costs as much as the call itself.
        for i, row in enumerate(rows):
            p.applyExternalForce(body, i - 1, row[3:6], row[0:3], frame, cid)
        for i in self._torqued:
            p.applyExternalTorque(body, i - 1, rows[i][6:9], frame, cid)
