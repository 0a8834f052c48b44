"""Streaming joint targets at the command rate, with the least delay after each frame.

The control loop runs at the camera's pace and submits one set of targets per frame. Each
submission goes out at once, so a command follows the frame that caused it within the time
it took to compute, and the stream stays locked to the camera instead of drifting against a
clock of its own. Two limits keep it at the command rate:

- no two commands closer than half a period (a frame that arrives just after another, on a
  busy machine, waits that long; the next one is then on time again, nothing cascades);
- no gap longer than a period and a half: the newest targets are sent again (a command rate
  above the control rate, or a camera frame that came late), so the robot's watchdog is fed;
- over the episode, the count of commands follows the clock: a stream more than one command
  behind (a camera slower than the command rate) repeats the newest targets half a period
  after the last command, and one a command ahead (a faster camera) holds the next targets
  until the clock catches up. A stream far behind (a camera dropout) is forgiven rather
  than made up in a burst.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

MIN_GAP = 0.5  # periods between two commands, at least
MAX_GAP = 1.5  # periods without a command, at most
FORGIVE = 3  # commands behind the clock beyond which the count restarts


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
        self._clock = clock
        self._sleep = sleep
        self.restart()
        self.sent = 0
        self.repeated = 0
        self.held = 0

    def restart(self) -> None:
        """Forget the targets and the timing (the robot has been stopped)."""
        self._last_s: float | None = None
        self._targets: np.ndarray | None = None
        self._pending = False
        self._count_from_s = 0.0
        self._counted = 0

    def _behind(self, now: float) -> float:
        """Commands the clock has asked for since the count began, minus those sent."""
        return (now - self._count_from_s) * self.rate_hz - self._counted

    def submit(self, targets: np.ndarray) -> bool:
        """New targets; returns whether they were sent at once."""
        now = self._clock()
        self._targets = targets
        if self._last_s is None:
            self._count_from_s, self._counted = now, 0
            self._send(now)
            return True
        if now - self._last_s >= MIN_GAP * self.period_s and self._behind(now) > -1.0:
            self._send(now)
            return True
        self._pending = True
        self.held += 1
        return False

    def service(self) -> float:
        """Send what is due now; returns when something next falls due (monotonic s)."""
        if self._targets is None or self._last_s is None:
            return math.inf
        now = self._clock()
        behind = self._behind(now)
        if behind > FORGIVE:
            self._count_from_s, self._counted = now - self.period_s, 0
            behind = 1.0
        if self._pending:
            # Held: due once half a period has passed and the clock has caught up.
            due = max(
                self._last_s + MIN_GAP * self.period_s,
                self._count_from_s + (self._counted - 1) * self.period_s,
            )
        elif behind > 1.0:
            due = self._last_s + MIN_GAP * self.period_s
        else:
            due = min(
                self._last_s + MAX_GAP * self.period_s,
                self._count_from_s + (self._counted + 1) * self.period_s,
            )
            due = max(due, self._last_s + MIN_GAP * self.period_s)
        if now < due:
            return due
        if not self._pending:
            self.repeated += 1
        self._send(now)
        return now + MIN_GAP * self.period_s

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
        self._counted += 1
        self._pending = False
        self._last_s = now
