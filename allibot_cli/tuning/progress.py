"""The progress line of ``allibot tune`` on standard error: trials, repeats, best mean speed.

On a terminal it is one line redrawn in place; in a log (not a terminal) it prints one line per
finished trial instead.
"""

from __future__ import annotations

import math
import sys
from typing import Any, TextIO

BAR_WIDTH = 24


class TuneProgress:
    def __init__(self, stream: TextIO | None = None, is_tty: bool | None = None):
        self.stream = stream or sys.stderr
        self.is_tty = self.stream.isatty() if is_tty is None else is_tty
        self.budget = self.trials = self.repeats_per_trial = self.repeats = 0
        self.best = math.nan
        self._drawn = False

    def start(self, budget: int, complete: int, repeats: int, best: float) -> None:
        self.budget, self.trials, self.repeats_per_trial = budget, complete, repeats
        self.repeats = complete * repeats
        self.best = best
        if self.is_tty:
            self._draw()
        else:
            self.stream.write(f"tuning: {self._status()}\n")
            self.stream.flush()

    def __call__(self, event: dict[str, Any]) -> None:
        kind = event.get("type")
        if kind == "repeat":
            self.repeats += 1
            self._draw()
        elif kind == "trial":
            self.trials += 1
            if not math.isfinite(self.best) or event["mean"] > self.best:
                self.best = event["mean"]
            params = ", ".join(f"{k}={v:.3g}" for k, v in sorted(event["params"].items()))
            self._line(
                f"trial {event['trial']}: {params} -> {event['mean']:.2f} ± {event['sd']:.2f} cm/s"
            )
        elif kind == "failed":
            self._line(
                f"trial {event['trial']}: no measured repeat ({', '.join(event['outcomes'])})"
            )
        elif kind == "interrupted":
            self._line(f"trial {event['trial']}: interrupted")

    def _status(self) -> str:
        total = max(1, self.budget * self.repeats_per_trial)
        filled = min(BAR_WIDTH, round(BAR_WIDTH * self.repeats / total))
        best = f"{self.best:.2f} cm/s" if math.isfinite(self.best) else "-"
        return (
            f"[{'#' * filled}{'-' * (BAR_WIDTH - filled)}] trials {self.trials}/{self.budget}  "
            f"repeats {self.repeats}/{self.budget * self.repeats_per_trial}  best {best}"
        )

    def _draw(self) -> None:
        if self.is_tty:
            self.stream.write("\r\033[K" + self._status())
            self.stream.flush()
            self._drawn = True

    def _line(self, text: str) -> None:
        if self.is_tty:
            self.stream.write("\r\033[K" + text + "\n")
            self._draw()
        else:
            self.stream.write(f"{text}   {self._status()}\n")
        self.stream.flush()

    def close(self) -> None:
        if self.is_tty and self._drawn:
            self.stream.write("\n")
            self.stream.flush()
