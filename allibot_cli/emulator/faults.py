"""Seeded fault injection on the emulated radio link: dropped, delayed, duplicated and
corrupted serial frames.

A ``--faults`` spec is a comma-separated list of ``name=value``::

    drop=0.05,dup=0.05,corrupt=0.01,delay=0.02,delay_ms=80,camera_dropout=0.01

``drop``, ``dup``, ``corrupt`` and ``delay`` are probabilities per frame (per radio packet),
drawn independently; ``delay_ms`` is how late a delayed frame arrives (default 100 ms, so it
lands behind newer frames, as a late radio retry does). A corrupted frame has one byte
replaced by a different random value, which CRC-16/CCITT always detects.

``camera_dropout`` is the probability, per camera frame, that the overhead camera stops
delivering for ``camera_dropout_ms`` (default 500 ms, longer than the host's 300 ms
lost-tracking limit); the virtual camera applies it (:mod:`~allibot_cli.emulator.camera_view`).
"""

from __future__ import annotations

import random
from dataclasses import dataclass, fields

from allibot_cli.errors import UsageError
from allibot_cli.link.protocol import CRC_LEN, HEADER_LEN, START_BYTE

_PROBABILITIES = ("drop", "dup", "corrupt", "delay", "camera_dropout")


@dataclass(frozen=True)
class FaultSpec:
    drop: float = 0.0
    dup: float = 0.0
    corrupt: float = 0.0
    delay: float = 0.0
    delay_ms: float = 100.0
    camera_dropout: float = 0.0
    camera_dropout_ms: float = 500.0

    @classmethod
    def parse(cls, spec: str | None, option: str = "--faults") -> FaultSpec:
        """Parse ``"drop=0.05,dup=0.05"``; empty or ``none`` means no faults."""
        text = (spec or "").strip()
        if text.lower() in ("", "none"):
            return cls()
        allowed = [f.name for f in fields(cls)]
        values: dict[str, float] = {}
        for item in text.split(","):
            name, sep, raw = item.strip().partition("=")
            name = name.strip()
            if not sep:
                raise UsageError(f"{option}: {item.strip()!r} is not name=value; e.g. drop=0.05")
            if name not in allowed:
                raise UsageError(f"{option}: unknown fault {name!r}; allowed: {', '.join(allowed)}")
            try:
                value = float(raw)
            except ValueError:
                raise UsageError(f"{option}: {name}={raw.strip()!r} is not a number") from None
            if name in _PROBABILITIES and not 0.0 <= value <= 1.0:
                raise UsageError(f"{option}: {name}={raw.strip()} is not a probability in [0, 1]")
            if name in ("delay_ms", "camera_dropout_ms") and not 0.0 < value <= 10000.0:
                raise UsageError(f"{option}: {name}={raw.strip()} must be in (0, 10000]")
            values[name] = value
        return cls(**values)

    @property
    def any(self) -> bool:
        return any(getattr(self, name) > 0 for name in _PROBABILITIES)

    def __str__(self) -> str:
        active = [f"{n}={getattr(self, n):g}" for n in _PROBABILITIES if getattr(self, n) > 0]
        if self.delay > 0:
            active.append(f"delay_ms={self.delay_ms:g}")
        if self.camera_dropout > 0:
            active.append(f"camera_dropout_ms={self.camera_dropout_ms:g}")
        return ",".join(active) or "none"


@dataclass
class FaultCounts:
    packets: int = 0
    dropped: int = 0
    duplicated: int = 0
    corrupted: int = 0
    delayed: int = 0


class FaultInjector:
    """Applies a :class:`FaultSpec` to packets, drawing from its own seeded generator."""

    def __init__(self, spec: FaultSpec, seed: int):
        self.spec = spec
        self.counts = FaultCounts()
        self._rng = random.Random(seed)

    def apply(self, packet: bytes, now_s: float) -> list[tuple[float, bytes]]:
        """What arrives, and when, for one packet sent at ``now_s``."""
        spec, rng, counts = self.spec, self._rng, self.counts
        counts.packets += 1
        # Draw every decision each time so one fault's rate does not shift another's stream.
        drop, dup, corrupt, delay = (rng.random() for _ in range(4))
        position, flip = rng.randrange(max(len(packet), 1)), rng.randrange(1, 256)
        if drop < spec.drop:
            counts.dropped += 1
            return []
        if corrupt < spec.corrupt and packet:
            counts.corrupted += 1
            damaged = bytearray(packet)
            damaged[position] ^= flip
            packet = bytes(damaged)
        at = now_s
        if delay < spec.delay:
            counts.delayed += 1
            at = now_s + spec.delay_ms / 1000.0
        out = [(at, packet)]
        if dup < spec.dup:
            counts.duplicated += 1
            out.append((at, packet))
        return out


class RadioPacketiser:
    """Cuts the host's byte stream into the packets an XBee in transparent mode would send.

    The host writes one frame per ``write`` call and the radio sends each write as one RF
    packet; reads from a pty may join or split writes, so the cut is made where each frame
    ends by its header's length byte. Bytes that do not start a frame go out as one packet of
    their own, and :meth:`flush` sends whatever is left when the line has gone quiet (the
    XBee's packetisation timeout).
    """

    def __init__(self) -> None:
        self._buf = bytearray()

    def feed(self, data: bytes) -> list[bytes]:
        buf = self._buf
        buf += data
        packets: list[bytes] = []
        while buf:
            if buf[0] != START_BYTE:
                end = buf.find(START_BYTE)
                end = len(buf) if end < 0 else end
            elif len(buf) < HEADER_LEN:
                break
            else:
                end = HEADER_LEN + buf[5] + CRC_LEN
                if len(buf) < end:
                    break
            packets.append(bytes(buf[:end]))
            del buf[:end]
        return packets

    def flush(self) -> list[bytes]:
        packet, self._buf = bytes(self._buf), bytearray()
        return [packet] if packet else []

    @property
    def pending(self) -> bool:
        return bool(self._buf)
