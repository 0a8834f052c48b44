"""Who puts the robot back at the start between repeats (``--operator``).

- ``prompt`` (default): ask on the terminal, wait for Enter, then for the robot to be seen,
  still, at the start;
- ``auto``: no question; wait until the robot is seen, still, at the start (someone, or
  something, puts it there);
- ``command:CMD``: run CMD (a shell command, e.g. the emulator's ``allibot emulate-reset
  --port 8081``, or a script driving a rig's return mechanism), then wait as ``auto`` does.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass

from allibot_cli.errors import BackendError, UsageError

OPERATOR_KINDS = "prompt, auto or command:CMD"
COMMAND_TIMEOUT_S = 120.0


@dataclass(frozen=True)
class Operator:
    kind: str  # "prompt", "auto" or "command"
    command: str = ""

    @classmethod
    def parse(cls, text: str) -> Operator:
        text = (text or "").strip()
        if text in ("prompt", "auto"):
            return cls(text)
        kind, sep, command = text.partition(":")
        if kind == "command" and sep:
            if not command.strip():
                raise UsageError("--operator command: needs a command after the colon")
            return cls("command", command.strip())
        raise UsageError(f"--operator {text!r}: allowed: {OPERATOR_KINDS}")

    def __str__(self) -> str:
        return f"command:{self.command}" if self.kind == "command" else self.kind

    def check_usable(self) -> None:
        if self.kind == "prompt" and not sys.stdin.isatty():
            raise UsageError(
                "--operator prompt asks on the terminal, but standard input is not one; "
                "use --operator auto or --operator command:CMD"
            )

    def put_back(self, where: str) -> None:
        """Ask for, or make, the robot's return to the start; ``where`` describes the pose."""
        if self.kind == "prompt":
            print(f"Put the robot at the start ({where}), then press Enter.", file=sys.stderr)
            try:
                sys.stdin.readline()
            except OSError as exc:
                raise BackendError(f"--operator prompt: cannot read the terminal ({exc})") from None
        elif self.kind == "command":
            try:
                done = subprocess.run(
                    self.command,
                    shell=True,
                    capture_output=True,
                    text=True,
                    timeout=COMMAND_TIMEOUT_S,
                    check=False,
                )
            except subprocess.TimeoutExpired:
                raise BackendError(
                    f"--operator command {self.command!r} did not finish in {COMMAND_TIMEOUT_S:g} s"
                ) from None
            if done.returncode != 0:
                why = (done.stderr or done.stdout).strip().splitlines()
                raise BackendError(
                    f"--operator command {self.command!r} failed with exit code "
                    f"{done.returncode}" + (f": {why[-1]}" if why else "")
                )
