"""The paper's cycloidal trot with a travelling body wave, as a pure vectorised function.

``joint_angles(t, params, body_offset, legs_offset)`` returns the 12 servo targets (rad) in the
joint order of :mod:`allibot_cli.robot`, for a scalar ``t`` or an array of times.

Where the paper's print is wrong, this module implements the continuous version:

1. The cycloidal ramp is printed ``alpha1 = 6t/T - (pi/2) sin(12 pi t/T)``. The standard
   cycloid ``tau - sin(2 pi tau)/(2 pi)`` with ``tau = 6t/T`` rises from 0 to 1 over T/6 with
   zero slope at both ends; the printed pi/2 factor is a typo (it would make the path jump).
2. The knee ramp on [T/4, 5T/12] is printed with the offset ``t - T/2``; it must start at T/4
   for the path to be continuous. The ramp on [3T/4, 11T/12] starts at 3T/4.
3. theta_K1 on [T/4, 5T/12] is printed ``-A_K alpha2`` although the next phase holds +A_K; the
   sign is a typo: it is ``+A_K alpha2``.
4. The body wave is printed ``A_B sin(2 pi t/T + 2 pi N dphi (i-1))``. With N dphi the *total*
   head-to-tail lag, the per-joint lag is N dphi / N of a cycle (the print multiplies by N once
   too often and puts every joint in phase for N dphi = 1). It is a lag: joint i trails joint
   i-1, so the wave travels from head to tail, which is what pushes a swimmer forward.
"""

from __future__ import annotations

import numpy as np

from allibot_cli.core.params import GaitParams
from allibot_cli.robot import ALLI_BOT, BODY_IDX, HIP_IDX, KNEE_IDX, N_JOINTS, JointMap


def cycloid(tau: np.ndarray) -> np.ndarray:
    """Cycloidal ramp 0 -> 1 on tau in [0, 1], zero slope at both ends; clipped outside."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau - np.sin(2.0 * np.pi * tau) / (2.0 * np.pi)


def _ramp(phase: np.ndarray, start: float) -> np.ndarray:
    """The cycloid over the sixth of a period that begins at ``start`` (fraction of T)."""
    return cycloid((phase - start) * 6.0)


def hip_pattern(phase: np.ndarray) -> np.ndarray:
    """Unit hip trajectory of legs 1 and 2 (eq. 1); legs 3 and 4 carry its negative (eq. 2)."""
    rise = -1.0 + 2.0 * _ramp(phase, 0.0)  # -1 -> +1 on [0, 1/6], then +1
    fall = 1.0 - 2.0 * _ramp(phase, 0.5)  # +1 -> -1 on [1/2, 2/3], then -1
    return np.where(phase < 0.5, rise, fall)


def knee_patterns(phase: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit knee trajectories (eqs. 4-7, corrected): (K1, K2); K4 = -K1 and K3 = -K2.

    K1 is 0 until T/4, ramps to 1 by 5T/12, holds to 3T/4, ramps back to 0 by 11T/12.
    K2 is -1 until T/4, ramps to 0 by 5T/12, holds to 3T/4, ramps to -1 by 11T/12.
    """
    lift = np.where(phase < 0.5, _ramp(phase, 0.25), 1.0 - _ramp(phase, 0.75))
    return lift, lift - 1.0


def joint_angles(
    t: float | np.ndarray,
    params: GaitParams,
    body_offset_rad: float | np.ndarray = 0.0,
    legs_offset_rad: float | np.ndarray = 0.0,
    joint_map: JointMap = ALLI_BOT,
) -> np.ndarray:
    """Servo targets (rad), shape ``t.shape + (12,)``, clamped to the robot's limits.

    ``body_offset_rad`` is gamma_B, added to every body joint; ``legs_offset_rad`` is gamma_L,
    added to every hip times the joint map's ``hip_steering_sign`` (front +, rear - on
    Alli-bot: see :mod:`allibot_cli.robot`). Either may be an array broadcastable to ``t``.
    """
    t = np.asarray(t, dtype=float)
    phase = np.mod(t / params.period_s, 1.0)
    out = np.empty((*t.shape, N_JOINTS))

    hip = params.hip_amplitude_rad * hip_pattern(phase)
    gamma_l = np.asarray(legs_offset_rad, dtype=float)
    for k, sign in enumerate((1.0, 1.0, -1.0, -1.0)):
        out[..., HIP_IDX[k]] = sign * hip + joint_map.hip_steering_sign[k] * gamma_l

    k1, k2 = knee_patterns(phase)
    a_k = params.knee_amplitude_rad
    out[..., KNEE_IDX[0]] = a_k * k1
    out[..., KNEE_IDX[1]] = a_k * k2
    out[..., KNEE_IDX[2]] = -a_k * k2
    out[..., KNEE_IDX[3]] = -a_k * k1

    lag_per_joint = params.body_phase_lag_cycles / len(BODY_IDX)
    gamma_b = np.asarray(body_offset_rad, dtype=float)
    for i, idx in enumerate(BODY_IDX):
        out[..., idx] = (
            params.body_amplitude_rad
            * np.sin(2.0 * np.pi * (t / params.period_s - lag_per_joint * i))
            + gamma_b
        )
    return joint_map.clamp(out)


def max_joint_speed(params: GaitParams) -> np.ndarray:
    """Upper bound of |d theta/dt| per joint (rad/s), without steering offsets.

    The cycloid's steepest slope is 2 (at mid-ramp) per unit tau, and tau advances 6/T per
    second: a ramp of height h has a peak speed of 12 h / T. The body sine peaks at 2 pi A / T.
    """
    speed = np.zeros(N_JOINTS)
    t = params.period_s
    speed[HIP_IDX] = 12.0 * 2.0 * params.hip_amplitude_rad / t
    speed[KNEE_IDX] = 12.0 * params.knee_amplitude_rad / t
    speed[BODY_IDX] = 2.0 * np.pi * params.body_amplitude_rad / t
    return speed
