"""The Alli-bot's joint map: joint order, leg numbering, servo directions and safety limits.

This is the one place the gait, every backend and the serial protocol read the robot from.

Joint order (the order of every 12-vector of joint targets in allibot, in the CSV export and
in the serial protocol):

====  ==========  =====================================================
 idx   name        what it is
====  ==========  =====================================================
  0    neck        body yaw joint 1 (head | torso front)
  1    torso       body yaw joint 2 (torso front | torso rear)
  2    tail_2      body yaw joint 3 (torso rear | tail 1)
  3    tail_1      body yaw joint 4 (tail 1 | tail 2)
  4    hip_1       leg 1, front left, proximal
  5    knee_1      leg 1, front left, distal
  6    hip_2       leg 2, front right
  7    knee_2      leg 2, front right
  8    hip_3       leg 3, rear left
  9    knee_3      leg 3, rear left
 10    hip_4       leg 4, rear right
 11    knee_4      leg 4, rear right
====  ==========  =====================================================

The body joints are named as in the paper (neck, torso, tail 2, tail 1, head to tail).

Leg numbering follows the paper's equations: legs 1 and 2 share the hip command and legs 3
and 4 carry its mirror (eqs. 1-2), knees 1 and 4 lift together, and so do knees 2 and 3
(eqs. 4-7). With front-left = 1, front-right = 2, rear-left = 3, rear-right = 4 that is a trot
once the right-hand servos are mounted mirrored: ``servo_direction`` (+1 left, -1 right)
times the servo angle is the angle in one physical sense shared by every leg, and in that
sense the diagonal pairs (1, 4) and (2, 3) swing and lift together, in antiphase. The gait
computes *servo* angles exactly as the paper prints them; a backend's joint angle is
``servo_direction * servo angle`` about an axis chosen per side so that the sense below holds.

Sign conventions every backend honours (the guidance relies on them):
- a positive body angle bends the chain so that the head turns left (counter-clockwise seen
  from above);
- in the shared physical sense (servo angle times ``servo_direction``), a positive hip angle
  swings the foot backward, the stance stroke when the foot is down, and a positive knee angle
  lifts the foot; a knee at 0 has the foot on the ground.

Steering (``hip_steering_sign``): the paper adds gamma_L to every hip servo. On a sprawled
trotter with mirrored right-hand servos that shifts every foot's stroke the same way in the
body frame, which crabs the whole robot sideways instead of turning it; in the simulator it
even turned the robot away from the goal. Adding gamma_L to the front hips and subtracting it
from the rear hips shifts the front pair's strokes one way and the rear pair's the other, so
the front of the robot crabs left while the rear crabs right: a yaw to the left for gamma_L
> 0, as the guidance expects. ``hip_steering_sign`` holds those signs, hips 1-4.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

BODY_JOINTS: tuple[str, ...] = ("neck", "torso", "tail_2", "tail_1")
LEG_NAMES: dict[int, str] = {1: "front left", 2: "front right", 3: "rear left", 4: "rear right"}
JOINT_NAMES: tuple[str, ...] = BODY_JOINTS + tuple(
    f"{kind}_{leg}" for leg in (1, 2, 3, 4) for kind in ("hip", "knee")
)
N_JOINTS = len(JOINT_NAMES)
BODY_IDX = np.array([JOINT_NAMES.index(n) for n in BODY_JOINTS])
HIP_IDX = np.array([JOINT_NAMES.index(f"hip_{leg}") for leg in (1, 2, 3, 4)])
KNEE_IDX = np.array([JOINT_NAMES.index(f"knee_{leg}") for leg in (1, 2, 3, 4)])

# The trot pairs diagonal legs (paper: "diagonal legs move together").
DIAGONAL_PAIRS: tuple[tuple[int, int], ...] = ((1, 4), (2, 3))

# Amplitude caps from the paper (avoid self-collision): knee 35 deg, body 40 deg. The paper
# gives no hip cap; 45 deg keeps a sprawled leg clear of its neighbour on the CAD model.
HIP_LIMIT_DEG = 45.0
KNEE_LIMIT_DEG = 35.0
BODY_LIMIT_DEG = 40.0

# HK 15328D: 12 kg*cm stall torque at 6 V, about 0.16 s per 60 deg unloaded.
SERVO_TORQUE_NM = 12.0 * 9.80665 / 100.0  # 1.177 N*m
SERVO_SPEED_RAD_S = math.radians(60.0) / 0.16  # 6.5 rad/s


@dataclass(frozen=True)
class JointMap:
    """Names, directions and limits of the 12 servos, in allibot's joint order."""

    names: tuple[str, ...] = JOINT_NAMES
    servo_direction: tuple[int, ...] = field(default=(1, 1, 1, 1, 1, 1, -1, -1, 1, 1, -1, -1))
    limit_deg: tuple[float, ...] = field(
        default=(BODY_LIMIT_DEG,) * 4 + (HIP_LIMIT_DEG, KNEE_LIMIT_DEG) * 4
    )
    hip_steering_sign: tuple[int, ...] = field(default=(1, 1, -1, -1))

    @property
    def limit_rad(self) -> np.ndarray:
        return np.radians(np.asarray(self.limit_deg))

    def clamp(self, joint_targets_rad: np.ndarray) -> np.ndarray:
        """Clip servo targets (rad) to the safety limits; the last line of defence."""
        lim = self.limit_rad
        return np.clip(joint_targets_rad, -lim, lim)

    def index(self, name: str) -> int:
        return self.names.index(name)


ALLI_BOT = JointMap()
