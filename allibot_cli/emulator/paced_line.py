"""A UART's timing: bytes come out of a serial line no faster than its baud carries them.

A pty moves bytes instantly whatever baud the host asked for, so the emulator runs every
byte it sends or receives through a :class:`PacedLine`: at 8N1 each byte occupies the line
for 10 bit times, and a byte is delivered when its last bit has arrived.
"""

from __future__ import annotations

import math
from collections import deque

BITS_PER_BYTE_8N1 = 10  # start bit, 8 data bits, stop bit


class PacedLine:
    """A first-in, first-out serial line at ``baud`` (8N1). Pure: times are passed in."""

    def __init__(self, baud: int):
        if baud <= 0:
            raise ValueError(f"baud must be positive, got {baud}")
        self.baud = baud
        self.byte_time_s = BITS_PER_BYTE_8N1 / baud
        self._segments: deque[list] = deque()  # [start_s, data, bytes delivered]
        self._free_at_s = -math.inf

    def push(self, data: bytes, at_s: float) -> None:
        """Start sending ``data`` at ``at_s``, or when the line is free if it is busy."""
        if not data:
            return
        start = max(at_s, self._free_at_s)
        self._segments.append([start, bytes(data), 0])
        self._free_at_s = start + len(data) * self.byte_time_s

    def pop_due(self, now_s: float) -> bytes:
        """Every byte whose last bit has arrived by ``now_s``, in order."""
        out = bytearray()
        while self._segments:
            segment = self._segments[0]
            start, data, done = segment
            due = min(len(data), int((now_s - start) / self.byte_time_s + 1e-6))
            if due > done:
                out += data[done:due]
                segment[2] = due
            if segment[2] < len(data):
                break
            self._segments.popleft()
        return bytes(out)

    def next_due_s(self) -> float | None:
        """When the segment at the head of the line has fully arrived; None when idle."""
        if not self._segments:
            return None
        start, data, _ = self._segments[0]
        return start + len(data) * self.byte_time_s

    @property
    def queued_bytes(self) -> int:
        return sum(len(data) - done for _, data, done in self._segments)
