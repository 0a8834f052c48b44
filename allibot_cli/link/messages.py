"""The messages of the host <-> robot serial protocol, version 1, and their payloads.

Field layouts, units and byte order are specified in ``docs/protocol.md``; framing (start
byte, header, CRC) lives in :mod:`allibot_cli.link.protocol`. Pure: no I/O.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import ClassVar

import numpy as np

from allibot_cli.robot import ALLI_BOT, N_JOINTS

PROTOCOL_VERSION = 1
NAME_LEN = 16  # robot name, ASCII, NUL-padded
JOINT_NAME_LEN = 8  # each joint name, ASCII, NUL-padded
INT16_MIN, INT16_MAX = -32768, 32767


class MessageType(IntEnum):
    # Host to robot: high bit clear. Robot to host: high bit set.
    HELLO = 0x01
    JOINT_TARGETS = 0x02
    STOP = 0x03
    ROBOT_INFO = 0x81
    STATUS = 0x82


HOST_TO_ROBOT = frozenset({MessageType.HELLO, MessageType.JOINT_TARGETS, MessageType.STOP})
ROBOT_TO_HOST = frozenset({MessageType.ROBOT_INFO, MessageType.STATUS})

_JOINT_TARGETS_STRUCT = struct.Struct(f">{N_JOINTS}h")
_ROBOT_INFO_HEAD = struct.Struct(f">B{NAME_LEN}sBHH")
_ROBOT_INFO_NAMES = struct.Struct(f">{N_JOINTS * JOINT_NAME_LEN}s")
_ROBOT_INFO_LIMITS = struct.Struct(f">{N_JOINTS}H")
_STATUS_STRUCT = struct.Struct(">HBHHHHHI")

PAYLOAD_LEN: dict[MessageType, int] = {
    MessageType.HELLO: 0,
    MessageType.JOINT_TARGETS: _JOINT_TARGETS_STRUCT.size,
    MessageType.STOP: 0,
    MessageType.ROBOT_INFO: _ROBOT_INFO_HEAD.size
    + _ROBOT_INFO_NAMES.size
    + _ROBOT_INFO_LIMITS.size,
    MessageType.STATUS: _STATUS_STRUCT.size,
}


class PayloadError(ValueError):
    """A payload whose CRC matched but whose content is not valid for version 1."""


# Status flag bits.
FLAG_ACTIVE = 0x01  # following JOINT_TARGETS, watchdog armed
FLAG_WATCHDOG = 0x02  # holding the safe pose because the watchdog tripped
FLAG_STOPPED = 0x04  # holding the safe pose because of a STOP
FLAG_LOW_BATTERY = 0x08
FLAG_SESSION = 0x10  # a HELLO has been accepted since boot


@dataclass(frozen=True)
class Hello:
    """Host to robot: start (or re-start) a session; the robot answers with ROBOT_INFO."""

    seq: int
    TYPE: ClassVar[MessageType] = MessageType.HELLO


@dataclass(frozen=True)
class Stop:
    """Host to robot: go to the safe pose now and stay there. Acted on whatever its ``seq``."""

    seq: int
    TYPE: ClassVar[MessageType] = MessageType.STOP


@dataclass(frozen=True)
class JointTargets:
    """Host to robot: the 12 servo targets, allibot's joint order, int16 centidegrees."""

    seq: int
    targets_cdeg: tuple[int, ...]
    TYPE: ClassVar[MessageType] = MessageType.JOINT_TARGETS

    @classmethod
    def from_radians(cls, seq: int, joint_targets_rad: Sequence[float] | np.ndarray):
        """Round to the nearest centidegree; values beyond int16 saturate (NaN is refused)."""
        q = np.asarray(joint_targets_rad, dtype=float)
        if q.shape != (N_JOINTS,):
            raise ValueError(f"expected {N_JOINTS} joint targets, got shape {q.shape}")
        if not np.all(np.isfinite(q)):
            raise ValueError(f"joint targets must be finite, got {q.tolist()}")
        cdeg = np.clip(np.rint(np.degrees(q) * 100.0), INT16_MIN, INT16_MAX).astype(int)
        return cls(seq, tuple(int(v) for v in cdeg))

    @property
    def radians(self) -> np.ndarray:
        return np.radians(np.asarray(self.targets_cdeg, dtype=float) / 100.0)


@dataclass(frozen=True)
class RobotInfo:
    """Robot to host, in answer to HELLO: who the robot is and how it behaves."""

    seq: int
    protocol_version: int = PROTOCOL_VERSION
    robot_name: str = "Alli-bot"
    joint_names: tuple[str, ...] = ALLI_BOT.names
    limits_cdeg: tuple[int, ...] = tuple(round(v * 100) for v in ALLI_BOT.limit_deg)
    watchdog_ms: int = 500
    status_period_ms: int = 100
    TYPE: ClassVar[MessageType] = MessageType.ROBOT_INFO

    @property
    def joint_count(self) -> int:
        return len(self.joint_names)


@dataclass(frozen=True)
class Status:
    """Robot to host, every ``status_period_ms`` and at once after a STOP or a watchdog trip."""

    seq: int
    last_seq: int  # newest host sequence number accepted (meaningful once SESSION is set)
    flags: int
    battery_mv: int
    watchdog_trips: int = 0  # since boot, wraps at 65536
    frames_accepted: int = 0
    frames_ignored: int = 0  # stale or duplicate sequence numbers
    frames_rejected: int = 0  # bad CRC or malformed
    uptime_ms: int = 0  # wraps at 2**32
    TYPE: ClassVar[MessageType] = MessageType.STATUS

    @property
    def active(self) -> bool:
        return bool(self.flags & FLAG_ACTIVE)

    @property
    def watchdog(self) -> bool:
        return bool(self.flags & FLAG_WATCHDOG)

    @property
    def stopped(self) -> bool:
        return bool(self.flags & FLAG_STOPPED)

    @property
    def low_battery(self) -> bool:
        return bool(self.flags & FLAG_LOW_BATTERY)

    @property
    def session(self) -> bool:
        return bool(self.flags & FLAG_SESSION)

    @property
    def battery_v(self) -> float:
        return self.battery_mv / 1000.0


Message = Hello | Stop | JointTargets | RobotInfo | Status


def _ascii_field(text: str, size: int, what: str) -> bytes:
    raw = text.encode("ascii")
    if len(raw) > size or b"\0" in raw:
        raise ValueError(f"{what} {text!r} must be at most {size} ASCII characters, no NUL")
    return raw.ljust(size, b"\0")


def pack_payload(msg: Message) -> bytes:
    """The payload bytes of ``msg``; a field out of range raises ValueError or struct.error."""
    if isinstance(msg, Hello | Stop):
        return b""
    if isinstance(msg, JointTargets):
        if len(msg.targets_cdeg) != N_JOINTS:
            raise ValueError(f"expected {N_JOINTS} joint targets, got {len(msg.targets_cdeg)}")
        return _JOINT_TARGETS_STRUCT.pack(*msg.targets_cdeg)
    if isinstance(msg, RobotInfo):
        if len(msg.joint_names) != N_JOINTS or len(msg.limits_cdeg) != N_JOINTS:
            raise ValueError(f"protocol version 1 describes exactly {N_JOINTS} joints")
        names = b"".join(_ascii_field(n, JOINT_NAME_LEN, "joint name") for n in msg.joint_names)
        return (
            _ROBOT_INFO_HEAD.pack(
                msg.protocol_version,
                _ascii_field(msg.robot_name, NAME_LEN, "robot name"),
                msg.joint_count,
                msg.watchdog_ms,
                msg.status_period_ms,
            )
            + names
            + _ROBOT_INFO_LIMITS.pack(*msg.limits_cdeg)
        )
    if isinstance(msg, Status):
        return _STATUS_STRUCT.pack(
            msg.last_seq,
            msg.flags,
            msg.battery_mv,
            msg.watchdog_trips,
            msg.frames_accepted,
            msg.frames_ignored,
            msg.frames_rejected,
            msg.uptime_ms,
        )
    raise TypeError(f"not a protocol message: {msg!r}")


def _ascii_text(raw: bytes) -> str:
    return raw.split(b"\0", 1)[0].decode("ascii", errors="replace")


def parse_payload(message_type: MessageType, seq: int, payload: bytes) -> Message:
    """The message in a payload of the right length; PayloadError if it is not valid."""
    if message_type is MessageType.HELLO:
        return Hello(seq)
    if message_type is MessageType.STOP:
        return Stop(seq)
    if message_type is MessageType.JOINT_TARGETS:
        return JointTargets(seq, _JOINT_TARGETS_STRUCT.unpack(payload))
    if message_type is MessageType.STATUS:
        return Status(seq, *_STATUS_STRUCT.unpack(payload))
    head = _ROBOT_INFO_HEAD.size
    version, name, count, watchdog_ms, status_ms = _ROBOT_INFO_HEAD.unpack(payload[:head])
    if count != N_JOINTS:
        raise PayloadError(f"ROBOT_INFO joint count {count}, version 1 requires {N_JOINTS}")
    names_raw = payload[head : head + _ROBOT_INFO_NAMES.size]
    names = tuple(
        _ascii_text(names_raw[i : i + JOINT_NAME_LEN])
        for i in range(0, len(names_raw), JOINT_NAME_LEN)
    )
    limits = _ROBOT_INFO_LIMITS.unpack(payload[head + _ROBOT_INFO_NAMES.size :])
    return RobotInfo(seq, version, _ascii_text(name), names, limits, watchdog_ms, status_ms)
