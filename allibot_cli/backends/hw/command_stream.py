"""Streaming joint targets at a fixed command rate, with the least delay after each frame.

Time is cut into slots of one command period on an absolute grid, so the rate cannot drift.
The grid is anchored half a slot before the episode's first frame: frames then arrive in the
middle of their slot and camera jitter of up to half a period does not push two frames into
one slot. The first targets submitted in a slot go out at once (a command follows the frame
that caused it within the time it took to compute); a second submission in the same slot
waits for the next one. A slot nothing was submitted in gets the newest targets again just
before it closes (a command rate above the camera's, or a frame that came late), so the
robot sees exactly one command per slot and never a burst.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

# A slot without a submission is filled this long before it ends (at most a quarter slot).
REPEAT_LEAD_S = 0.002


class CommandStream:
    def __init__(
        self,
        send: Callable[[np.ndarray], None],
        rate_hz: float,
        *,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ):
        self._send_fn = send
        self.rate_hz = float(rate_hz)
        self.period_s = 1.0 / self.rate_hz
        self._lead_s = min(REPEAT_LEAD_S, self.period_s / 4)
        self._clock = clock
        self._sleep = sleep
        self.restart()
        self.sent = 0
        self.repeated = 0
        self.held = 0

    def restart(self) -> None:
        """Forget the targets and the grid (the robot has been stopped)."""
        self._origin_s: float | None = None
        self._last_slot = -1
        self._targets: np.ndarray | None = None
        self._pending = False

    def anchor(self, first_frame_s: float) -> None:
        """Put the grid so that frames arriving every period from this one fall mid-slot."""
        if self._origin_s is None:
            self._origin_s = first_frame_s - self.period_s / 2

    def _slot(self, t: float) -> int:
        assert self._origin_s is not None
        return math.floor((t - self._origin_s) / self.period_s)

    def submit(self, targets: np.ndarray) -> bool:
        """New targets; returns whether they were sent at once."""
        now = self._clock()
        self.anchor(now)
        self._targets = targets
        if self._slot(now) > self._last_slot:
            self._send(now)
            return True
        self._pending = True
        self.held += 1
        return False

    def service(self) -> float:
        """Send what is due now; returns when something next falls due (monotonic s)."""
        if self._targets is None or self._origin_s is None:
            return math.inf
        now = self._clock()
        k = self._slot(now)
        if k > self._last_slot:
            slot_end = self._origin_s + (k + 1) * self.period_s
            if self._pending or now >= slot_end - self._lead_s:
                if not self._pending:
                    self.repeated += 1
                self._send(now)
                k = self._last_slot
            else:
                return slot_end - self._lead_s
        if self._pending:
            return self._origin_s + (k + 1) * self.period_s
        return self._origin_s + (k + 2) * self.period_s - self._lead_s

    def wait_until(self, deadline_s: float) -> None:
        """Sleep until ``deadline_s``, keeping the stream going on the way."""
        while True:
            due = self.service()
            now = self._clock()
            if now >= deadline_s:
                return
            self._sleep(max(0.0, min(due, deadline_s) - now))

    def _send(self, now: float) -> None:
        assert self._targets is not None
        self._send_fn(self._targets)
        self.sent += 1
        self._pending = False
        self._last_slot = self._slot(now)
