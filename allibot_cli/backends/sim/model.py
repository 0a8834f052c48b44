"""The simulated Alli-bot: one documented robot description, and the URDF generated from it.

Dimensions and masses are estimates for a ~1.5 kg, ~0.6 m Alli-bot built from twelve
HK 15328D servos; the paper gives the servo (12 kg*cm) and says the simulation model was made
of cuboids from the CAD model, but prints no dimensions, so these are plausible values, not
measurements:

- an HK 15328D is a standard-size servo of about 40 x 20 x 38 mm and ~56 g; every link that
  carries a servo is at least that big and heavy;
- the body is five links, head | torso front | torso rear | tail 1 | tail 2, 0.09 + 0.14 +
  0.14 + 0.10 + 0.10 m long with 5 mm gaps at the four yaw joints: 0.59 m nose to tail;
  widths 7, 10, 10, 6 and 4.5 cm, heights 4-5 cm (a servo lying on its side, plus a shell);
- masses: head 0.15 kg (the neck servo's horn plate, shell), torso front 0.40 kg (neck and two
  hip servos, battery), torso rear 0.30 kg (torso servo, two hip servos), tail 1 0.10 kg (tail
  2 servo), tail 2 0.06 kg (tail 1 servo); each thigh 0.07 kg (its knee servo), each shank
  with its foot 0.03 kg: 1.41 kg in all, the centre of mass 1.5 mm behind the middle of the
  hips (front hips at the torso front's centre, rear hips at the torso rear's, 0.145 m apart);
- legs sprawl sideways: a horizontal thigh 6 cm from the hip (a yaw joint on the side of the
  torso) to the knee, and a 6 cm shank leaning 35 deg outwards at knee 0 to a 12 mm foot ball;
  the belly clears the floor by 4.2 cm;
- the links displace 2.4 litres, so in water the robot floats with its body about half under.

Frames follow :mod:`allibot_cli.robot`: x forward, y left, z up, the base link is the torso
front. Every joint axis is chosen so that the joint's positive angle is the shared physical
sense (so a joint angle is ``servo_direction * servo angle``): body joints turn the head left
(the neck's child is the head, +z; the other three carry the tail side, -z); hips swing the
foot backward (+z on the left, -z on the right); knees lift the foot, swinging the shank
outwards about the thigh's forward axis (+x on the left, -x on the right).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

FOOT_RADIUS_M = 0.012
THIGH_LENGTH_M = 0.06
SHANK_LENGTH_M = 0.06
# At knee 0 the shank leans outwards, as a sprawled reptile's does: lifting then raises the
# foot by l (cos s - cos(s + knee)), 19 mm at a 25 deg knee, instead of 6 mm from vertical.
SHANK_SPLAY_DEG = 35.0
# Hips (and the body's centre) above the floor with every knee at 0.
HIP_HEIGHT_M = SHANK_LENGTH_M * math.cos(math.radians(SHANK_SPLAY_DEG)) + FOOT_RADIUS_M
JOINT_GAP_M = 0.005
LEG_MASS_KG = (0.07, 0.03)  # thigh, shank with foot


@dataclass(frozen=True)
class BodyLink:
    name: str
    length_m: float
    width_m: float
    height_m: float
    mass_kg: float


BODY_LINKS: tuple[BodyLink, ...] = (
    BodyLink("head", 0.09, 0.07, 0.05, 0.15),
    BodyLink("torso_front", 0.14, 0.10, 0.05, 0.40),
    BodyLink("torso_rear", 0.14, 0.10, 0.05, 0.30),
    BodyLink("tail_1_link", 0.10, 0.06, 0.045, 0.10),
    BodyLink("tail_2_link", 0.10, 0.045, 0.04, 0.06),
)
# (leg number, body link carrying the hip, +1 left / -1 right)
LEGS: tuple[tuple[int, str, int], ...] = (
    (1, "torso_front", 1),
    (2, "torso_front", -1),
    (3, "torso_rear", 1),
    (4, "torso_rear", -1),
)
FRONT_MARKER_LINK = "torso_front"  # red marker
REAR_MARKER_LINK = "torso_rear"  # green marker
TILT_LINK = "torso_front"


def total_mass_kg() -> float:
    return sum(b.mass_kg for b in BODY_LINKS) + len(LEGS) * sum(LEG_MASS_KG)


def _box_inertia(m: float, sx: float, sy: float, sz: float) -> str:
    ixx = m * (sy * sy + sz * sz) / 12.0
    iyy = m * (sx * sx + sz * sz) / 12.0
    izz = m * (sx * sx + sy * sy) / 12.0
    return f'<inertia ixx="{ixx:.3e}" ixy="0" ixz="0" iyy="{iyy:.3e}" iyz="0" izz="{izz:.3e}"/>'


def _link(
    name: str,
    mass: float,
    boxes: list[tuple[tuple[float, ...], tuple[float, ...]]],
    sphere: tuple[tuple[float, ...], float] | None = None,
    inertial_xyz: tuple[float, ...] = (0.0, 0.0, 0.0),
) -> str:
    """A link of boxes ((size), (origin)) and an optional foot sphere ((origin), radius)."""
    size0 = boxes[0][0]
    parts = [
        f'<link name="{name}">',
        "<inertial>",
        f'<origin xyz="{_xyz(inertial_xyz)}"/>',
        f'<mass value="{mass}"/>',
        _box_inertia(mass, *size0),
        "</inertial>",
    ]
    for size, origin in boxes:
        geom = f'<origin xyz="{_xyz(origin)}"/><geometry><box size="{_xyz(size)}"/></geometry>'
        parts += [f"<visual>{geom}</visual>", f"<collision>{geom}</collision>"]
    if sphere is not None:
        origin, radius = sphere
        geom = f'<origin xyz="{_xyz(origin)}"/><geometry><sphere radius="{radius}"/></geometry>'
        parts += [f"<visual>{geom}</visual>", f"<collision>{geom}</collision>"]
    parts.append("</link>")
    return "".join(parts)


def _xyz(v: tuple[float, ...]) -> str:
    return " ".join(f"{x:.6g}" for x in v)


def _joint(
    name: str,
    parent: str,
    child: str,
    origin: tuple[float, ...],
    axis: tuple[float, ...],
    limit_rad: float,
    rpy: tuple[float, ...] = (0.0, 0.0, 0.0),
) -> str:
    from allibot_cli.robot import SERVO_SPEED_RAD_S, SERVO_TORQUE_NM

    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{_xyz(origin)}" rpy="{_xyz(rpy)}"/><axis xyz="{_xyz(axis)}"/>'
        f'<limit lower="{-limit_rad:.6g}" upper="{limit_rad:.6g}" '
        f'effort="{SERVO_TORQUE_NM:.6g}" velocity="{SERVO_SPEED_RAD_S:.6g}"/></joint>'
    )


def link_centres_x() -> dict[str, float]:
    """Body link centres along x, relative to the torso front's centre."""
    by_name = {b.name: b for b in BODY_LINKS}
    front = by_name["torso_front"]
    head = by_name["head"]
    xs = {"torso_front": 0.0, "head": front.length_m / 2 + JOINT_GAP_M + head.length_m / 2}
    x_end = -front.length_m / 2
    for b in BODY_LINKS[2:]:
        xs[b.name] = x_end - JOINT_GAP_M - b.length_m / 2
        x_end = xs[b.name] - b.length_m / 2
    return xs


def urdf_text() -> str:
    """The URDF of the robot described in this module (joint names as in ``JOINT_NAMES``)."""
    from math import radians

    from allibot_cli.robot import BODY_LIMIT_DEG, HIP_LIMIT_DEG, KNEE_LIMIT_DEG

    # URDF limits sit outside the servo limits (the gait clamps to those): they only stop a
    # wild target from folding the model through itself; the hip's leaves room for steering.
    return _assemble(
        radians(BODY_LIMIT_DEG + 5.0), radians(HIP_LIMIT_DEG + 20.0), radians(KNEE_LIMIT_DEG + 5.0)
    )


def _assemble(body_lim: float, hip_lim: float, knee_lim: float) -> str:
    xs = link_centres_x()
    by_name = {b.name: b for b in BODY_LINKS}
    parts = ['<?xml version="1.0"?>', '<robot name="allibot">']
    # Each body link's frame is at its joint to the parent (the base's at its centre), so a
    # joint rotates the child about the gap between the two links.
    joint_x = {"torso_front": 0.0}
    chain = [
        ("neck", "torso_front", "head", +1.0),
        ("torso", "torso_front", "torso_rear", -1.0),
        ("tail_2", "torso_rear", "tail_1_link", -1.0),
        ("tail_1", "tail_1_link", "tail_2_link", -1.0),
    ]
    for _, parent, child, _sign in chain:
        pl = by_name[parent].length_m
        toward = 1.0 if xs[child] > xs[parent] else -1.0
        joint_x[child] = xs[parent] + toward * (pl / 2 + JOINT_GAP_M / 2)
    for b in BODY_LINKS:
        centre = (xs[b.name] - joint_x[b.name], 0.0, 0.0)
        parts.append(
            _link(
                b.name,
                b.mass_kg,
                [((b.length_m, b.width_m, b.height_m), centre)],
                inertial_xyz=centre,
            )
        )
    for joint, parent, child, sign in chain:
        origin = (joint_x[child] - joint_x[parent], 0.0, 0.0)
        parts.append(_joint(joint, parent, child, origin, (0.0, 0.0, sign), body_lim))
    thigh_m, shank_m = LEG_MASS_KG
    for leg, body, side in LEGS:
        b = by_name[body]
        hip_origin = (xs[body] - joint_x[body], side * b.width_m / 2, 0.0)
        thigh, shank = f"thigh_{leg}", f"shank_{leg}"
        t_centre = (0.0, side * THIGH_LENGTH_M / 2, 0.0)
        parts.append(
            _link(
                thigh, thigh_m, [((0.025, THIGH_LENGTH_M, 0.025), t_centre)], inertial_xyz=t_centre
            )
        )
        s_centre = (0.0, 0.0, -SHANK_LENGTH_M / 2)
        parts.append(
            _link(
                shank,
                shank_m,
                [((0.015, 0.015, SHANK_LENGTH_M), s_centre)],
                sphere=((0.0, 0.0, -SHANK_LENGTH_M), FOOT_RADIUS_M),
                inertial_xyz=(0.0, 0.0, -0.6 * SHANK_LENGTH_M),
            )
        )
        parts.append(_joint(f"hip_{leg}", body, thigh, hip_origin, (0.0, 0.0, side), hip_lim))
        parts.append(
            _joint(
                f"knee_{leg}",
                thigh,
                shank,
                (0.0, side * THIGH_LENGTH_M, 0.0),
                (side, 0.0, 0.0),
                knee_lim,
                rpy=(side * math.radians(SHANK_SPLAY_DEG), 0.0, 0.0),
            )
        )
    parts.append("</robot>")
    return "\n".join(parts)


def write_urdf(directory: Path) -> Path:
    """Write the generated URDF into ``directory`` and return its path."""
    path = directory / "allibot.urdf"
    path.write_text(urdf_text(), encoding="utf-8")
    return path
