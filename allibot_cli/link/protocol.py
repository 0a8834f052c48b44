"""The host <-> robot serial protocol, version 1: messages, framing, and a streaming decoder.

Pure: no I/O, no threads, no clock. ``docs/protocol.md`` is the specification a firmware
author implements; this module is the reference implementation, and the test suite checks
the two against each other through the test vectors at the end of that page.

Frame (every multi-byte field big-endian)::

    A5 | VER | TYPE | SEQ_hi SEQ_lo | LEN | PAYLOAD (LEN bytes) | CRC_hi CRC_lo

CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor) over VER through
the last payload byte. Every type has one payload length in this version, so a receiver
knows where a frame ends from its first six bytes and rejects a length that does not match.
"""

from __future__ import annotations

import binascii
import struct
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from enum import IntEnum
from typing import ClassVar

import numpy as np

from allibot_cli.link.sequence import SEQ_MASK
from allibot_cli.robot import ALLI_BOT, N_JOINTS

START_BYTE = 0xA5
PROTOCOL_VERSION = 1
HEADER_LEN = 6  # start, version, type, seq (2), length
CRC_LEN = 2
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


def frame_length(message_type: MessageType) -> int:
    """Bytes on the wire for one frame of this type, start byte and CRC included."""
    return HEADER_LEN + PAYLOAD_LEN[message_type] + CRC_LEN


JOINT_TARGETS_FRAME_LEN = frame_length(MessageType.JOINT_TARGETS)
MAX_FRAME_LEN = max(frame_length(t) for t in MessageType)


def crc16_ccitt_false(data: bytes | bytearray | memoryview) -> int:
    """CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, not reflected, no final xor."""
    return binascii.crc_hqx(data, 0xFFFF)


class FrameError(ValueError):
    """One buffer that is not exactly one valid frame (only :func:`decode_frame` raises it)."""


# Status flag bits.
FLAG_ACTIVE = 0x01  # following JOINT_TARGETS, watchdog armed
FLAG_WATCHDOG = 0x02  # holding the safe pose because the watchdog tripped
FLAG_STOPPED = 0x04  # holding the safe pose because of a STOP
FLAG_LOW_BATTERY = 0x08
FLAG_SESSION = 0x10  # a HELLO has been accepted since boot


def _check_seq(seq: int) -> None:
    if not 0 <= seq <= SEQ_MASK:
        raise ValueError(f"sequence number {seq} is outside 0..65535")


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


def _payload(msg: Message) -> bytes:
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


def encode(msg: Message) -> bytes:
    """The frame for ``msg``, ready for one ``write`` call. Bad field values raise ValueError."""
    _check_seq(msg.seq)
    try:
        payload = _payload(msg)
    except struct.error as exc:
        raise ValueError(f"{type(msg).__name__}: a field is out of range ({exc})") from None
    body = struct.pack(">BBHB", PROTOCOL_VERSION, msg.TYPE, msg.seq, len(payload)) + payload
    return bytes([START_BYTE]) + body + struct.pack(">H", crc16_ccitt_false(body))


def _ascii_text(raw: bytes) -> str:
    return raw.split(b"\0", 1)[0].decode("ascii", errors="replace")


def _parse(message_type: MessageType, seq: int, payload: bytes) -> Message:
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
        raise FrameError(f"ROBOT_INFO joint count {count}, version 1 requires {N_JOINTS}")
    names_raw = payload[head : head + _ROBOT_INFO_NAMES.size]
    names = tuple(
        _ascii_text(names_raw[i : i + JOINT_NAME_LEN])
        for i in range(0, len(names_raw), JOINT_NAME_LEN)
    )
    limits = _ROBOT_INFO_LIMITS.unpack(payload[head + _ROBOT_INFO_NAMES.size :])
    return RobotInfo(seq, version, _ascii_text(name), names, limits, watchdog_ms, status_ms)


def _crc_ok(buf: bytes | bytearray | memoryview, size: int) -> bool:
    """Whether the frame of ``size`` bytes at the start of ``buf`` carries a matching CRC."""
    return crc16_ccitt_false(buf[1 : size - CRC_LEN]) == (buf[size - 2] << 8 | buf[size - 1])


def _header_problem(buf: bytes | bytearray, accept: frozenset[MessageType]) -> str | None:
    """Why the six header bytes at the start of ``buf`` cannot begin a frame, or None."""
    if buf[0] != START_BYTE:
        return "no start byte"
    if buf[1] != PROTOCOL_VERSION:
        return f"version {buf[1]}, expected {PROTOCOL_VERSION}"
    try:
        message_type = MessageType(buf[2])
    except ValueError:
        return f"unknown type 0x{buf[2]:02X}"
    if message_type not in accept:
        return f"type {message_type.name} not expected in this direction"
    if buf[5] != PAYLOAD_LEN[message_type]:
        return f"length {buf[5]} for {message_type.name}, expected {PAYLOAD_LEN[message_type]}"
    return None


def decode_frame(frame: bytes, accept: Iterable[MessageType] = MessageType) -> Message:
    """Decode exactly one frame; raise :class:`FrameError` saying what is wrong with it."""
    accept = frozenset(accept)
    if len(frame) < HEADER_LEN + CRC_LEN:
        raise FrameError(f"{len(frame)} bytes is shorter than any frame")
    problem = _header_problem(frame, accept)
    if problem:
        raise FrameError(problem)
    message_type = MessageType(frame[2])
    if len(frame) != frame_length(message_type):
        expected = frame_length(message_type)
        raise FrameError(f"{len(frame)} bytes, a {message_type.name} frame has {expected}")
    body, crc = frame[1:-CRC_LEN], struct.unpack(">H", frame[-CRC_LEN:])[0]
    if crc16_ccitt_false(body) != crc:
        raise FrameError(f"CRC 0x{crc:04X}, computed 0x{crc16_ccitt_false(body):04X}")
    seq = struct.unpack(">H", frame[3:5])[0]
    return _parse(message_type, seq, bytes(frame[HEADER_LEN:-CRC_LEN]))


@dataclass
class DecoderStats:
    frames: int = 0  # frames decoded and returned
    crc_errors: int = 0  # a plausible header whose CRC did not match
    malformed: int = 0  # CRC matched but the payload is not valid for version 1
    bytes_discarded: int = 0  # bytes skipped while hunting for a start byte

    @property
    def rejected(self) -> int:
        return self.crc_errors + self.malformed


@dataclass
class FrameDecoder:
    """Turns a byte stream, in chunks of any size, into messages.

    Hunts for a start byte, checks the header (version, a type expected in this direction,
    the type's length), waits for the whole frame and checks its CRC. On any failure it drops
    only the start byte and hunts again from the next byte, so a false start inside garbage
    never swallows the real frame behind it. While waiting for the rest of a frame it also
    looks for a complete valid frame further on, so a truncated frame does not delay the one
    after it. :meth:`feed` never raises on bytes and never
    returns a frame whose CRC does not match; it holds at most ``MAX_FRAME_LEN - 1`` bytes.
    """

    accept: frozenset[MessageType] = field(default_factory=lambda: frozenset(MessageType))
    stats: DecoderStats = field(default_factory=DecoderStats)

    def __post_init__(self) -> None:
        self.accept = frozenset(self.accept)
        self._buf = bytearray()

    def feed(self, data: bytes | bytearray | memoryview) -> list[Message]:
        self._buf += data
        out: list[Message] = []
        buf = self._buf
        while buf:
            start = buf.find(START_BYTE)
            if start < 0:
                self.stats.bytes_discarded += len(buf)
                buf.clear()
                break
            if start:
                self.stats.bytes_discarded += start
                del buf[:start]
            if len(buf) < HEADER_LEN:
                break
            if _header_problem(buf, self.accept):
                self.stats.bytes_discarded += 1
                del buf[0]
                continue
            message_type = MessageType(buf[2])
            size = frame_length(message_type)
            if len(buf) < size:
                later = self._complete_frame_after_head(buf)
                if later < 0:
                    break
                # Frames never overlap: the head was truncated, do not let it hold up the
                # complete frame behind it.
                self.stats.crc_errors += 1
                self.stats.bytes_discarded += later
                del buf[:later]
                continue
            if not _crc_ok(buf, size):
                self.stats.crc_errors += 1
                del buf[0]
                continue
            try:
                msg = _parse(message_type, buf[3] << 8 | buf[4], bytes(buf[HEADER_LEN : size - 2]))
            except (FrameError, struct.error, ValueError):
                self.stats.malformed += 1
                del buf[0]
                continue
            del buf[:size]
            self.stats.frames += 1
            out.append(msg)
        return out

    def _complete_frame_after_head(self, buf: bytearray) -> int:
        """Where a complete, valid frame starts after the head's start byte, or -1."""
        i = buf.find(START_BYTE, 1)
        while 0 < i <= len(buf) - HEADER_LEN - CRC_LEN:
            if not _header_problem(buf[i : i + HEADER_LEN], self.accept):
                size = frame_length(MessageType(buf[i + 2]))
                if len(buf) - i >= size and _crc_ok(buf[i : i + size], size):
                    return i
            i = buf.find(START_BYTE, i + 1)
        return -1

    def pending(self) -> int:
        """Bytes held while waiting for the rest of a frame."""
        return len(self._buf)
