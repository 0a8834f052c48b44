"""Which URDF joints and links are Alli-bot's: the built-in model's, or a user's joint map.

A user substituting their own robot gives the simulator a URDF plus a YAML joint map::

    joints:                      # every allibot joint -> a URDF joint and a direction
      neck:   {urdf: head_yaw, direction: 1}
      torso:  {urdf: spine_yaw, direction: -1}
      ...                        # all 12 of allibot_cli.robot.JOINT_NAMES
    front_marker_link: chest     # red marker (a marker sits at its link's centre of mass)
    rear_marker_link: pelvis     # green marker
    tilt_link: chest             # whose roll/pitch decides a fall; default: the base link

``direction`` maps allibot's servo angle to the URDF joint angle (URDF angle = direction *
servo angle); it folds the servo's mounting and the URDF axis together, so choose it so that
the sign conventions of :mod:`allibot_cli.robot` hold on the user's model.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, ValidationError

from allibot_cli.errors import UsageError
from allibot_cli.robot import ALLI_BOT, JOINT_NAMES


class _Joint(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    urdf: str
    direction: Literal[1, -1] = 1


class JointMapFile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    joints: dict[str, _Joint]
    front_marker_link: str
    rear_marker_link: str
    tilt_link: str | None = None


@dataclass(frozen=True)
class RobotDescription:
    """A URDF and how allibot drives it; joint lists are in allibot's joint order."""

    urdf_path: Path
    urdf_joints: tuple[str, ...]
    directions: tuple[int, ...]
    front_marker_link: str
    rear_marker_link: str
    tilt_link: str | None  # None: the base link
    source: str  # what to name in error messages


def builtin_description(urdf_path: Path) -> RobotDescription:
    from allibot_cli.backends.sim import model

    return RobotDescription(
        urdf_path=urdf_path,
        urdf_joints=JOINT_NAMES,
        directions=ALLI_BOT.servo_direction,
        front_marker_link=model.FRONT_MARKER_LINK,
        rear_marker_link=model.REAR_MARKER_LINK,
        tilt_link=None,
        source="built-in Alli-bot model",
    )


def load_joint_map(path: Path, urdf_path: Path) -> RobotDescription:
    """Read a joint map file; checks its form here, its names against the URDF at load."""
    import yaml

    if not path.is_file():
        raise UsageError(f"joint map {path} does not exist")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise UsageError(f"joint map {path}: YAML syntax error: {exc}".splitlines()[0]) from None
    try:
        parsed = JointMapFile.model_validate(data)
    except ValidationError as exc:
        from allibot_cli.config.loading import format_validation_error

        raise UsageError(format_validation_error(f"joint map {path}", exc)) from None
    unknown = sorted(set(parsed.joints) - set(JOINT_NAMES))
    if unknown:
        raise UsageError(
            f"joint map {path}: joints.{unknown[0]}: not an allibot joint; "
            f"allowed: {', '.join(JOINT_NAMES)}"
        )
    missing = [n for n in JOINT_NAMES if n not in parsed.joints]
    if missing:
        raise UsageError(
            f"joint map {path}: joints: missing {', '.join(missing)}; "
            f"all 12 must be mapped: {', '.join(JOINT_NAMES)}"
        )
    return RobotDescription(
        urdf_path=urdf_path,
        urdf_joints=tuple(parsed.joints[n].urdf for n in JOINT_NAMES),
        directions=tuple(parsed.joints[n].direction for n in JOINT_NAMES),
        front_marker_link=parsed.front_marker_link,
        rear_marker_link=parsed.rear_marker_link,
        tilt_link=parsed.tilt_link,
        source=f"joint map {path}",
    )


def resolve(p, cid: int, body: int, desc: RobotDescription) -> tuple[list[int], dict[str, int]]:
    """URDF joint indices in allibot order, and every link name -> link index (base -1)."""
    joints: dict[str, int] = {}
    links: dict[str, int] = {}
    base_name = p.getBodyInfo(body, physicsClientId=cid)[0].decode()
    links[base_name] = -1
    for j in range(p.getNumJoints(body, physicsClientId=cid)):
        info = p.getJointInfo(body, j, physicsClientId=cid)
        joints[info[1].decode()] = j
        links[info[12].decode()] = j
    indices = []
    for name, urdf_name in zip(JOINT_NAMES, desc.urdf_joints, strict=True):
        if urdf_name not in joints:
            raise UsageError(
                f"{desc.source}: joints.{name} names URDF joint {urdf_name!r}, which "
                f"{desc.urdf_path.name} does not have; its joints: {', '.join(joints) or 'none'}"
            )
        indices.append(joints[urdf_name])
    for field in ("front_marker_link", "rear_marker_link", "tilt_link"):
        link = getattr(desc, field)
        if link is not None and link not in links:
            raise UsageError(
                f"{desc.source}: {field} {link!r} is not a link of {desc.urdf_path.name}; "
                f"its links: {', '.join(links)}"
            )
    return indices, links
