"""The host <-> robot serial protocol, version 1: framing, CRC, and a streaming decoder.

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
from collections.abc import Iterable
from dataclasses import dataclass, field

from allibot_cli.link.messages import (
    FLAG_ACTIVE,
    FLAG_LOW_BATTERY,
    FLAG_SESSION,
    FLAG_STOPPED,
    FLAG_WATCHDOG,
    HOST_TO_ROBOT,
    PAYLOAD_LEN,
    PROTOCOL_VERSION,
    ROBOT_TO_HOST,
    Hello,
    JointTargets,
    Message,
    MessageType,
    PayloadError,
    RobotInfo,
    Status,
    Stop,
    pack_payload,
    parse_payload,
)
from allibot_cli.link.sequence import SEQ_MASK

__all__ = [
    "CRC_LEN",
    "FLAG_ACTIVE",
    "FLAG_LOW_BATTERY",
    "FLAG_SESSION",
    "FLAG_STOPPED",
    "FLAG_WATCHDOG",
    "HEADER_LEN",
    "HOST_TO_ROBOT",
    "JOINT_TARGETS_FRAME_LEN",
    "MAX_FRAME_LEN",
    "PAYLOAD_LEN",
    "PROTOCOL_VERSION",
    "ROBOT_TO_HOST",
    "START_BYTE",
    "DecoderStats",
    "FrameDecoder",
    "FrameError",
    "Hello",
    "JointTargets",
    "Message",
    "MessageType",
    "RobotInfo",
    "Status",
    "Stop",
    "crc16_ccitt_false",
    "decode_frame",
    "encode",
    "frame_length",
]

START_BYTE = 0xA5
HEADER_LEN = 6  # start, version, type, seq (2), length
CRC_LEN = 2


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


def _check_seq(seq: int) -> None:
    if not 0 <= seq <= SEQ_MASK:
        raise ValueError(f"sequence number {seq} is outside 0..65535")


def encode(msg: Message) -> bytes:
    """The frame for ``msg``, ready for one ``write`` call. Bad field values raise ValueError."""
    _check_seq(msg.seq)
    try:
        payload = pack_payload(msg)
    except struct.error as exc:
        raise ValueError(f"{type(msg).__name__}: a field is out of range ({exc})") from None
    body = struct.pack(">BBHB", PROTOCOL_VERSION, msg.TYPE, msg.seq, len(payload)) + payload
    return bytes([START_BYTE]) + body + struct.pack(">H", crc16_ccitt_false(body))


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
    try:
        return parse_payload(message_type, seq, bytes(frame[HEADER_LEN:-CRC_LEN]))
    except PayloadError as exc:
        raise FrameError(str(exc)) from None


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
                msg = parse_payload(
                    message_type, buf[3] << 8 | buf[4], bytes(buf[HEADER_LEN : size - 2])
                )
            except (PayloadError, struct.error, ValueError):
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
