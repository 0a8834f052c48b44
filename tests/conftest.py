"""Shared fixtures: the CLI run as a user runs it, in a temporary working directory."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

ALLIBOT = Path(sys.executable).with_name("allibot")

# A suite started in the background (CI, nohup) inherits SIGINT as ignored, and so would every
# allibot subprocess; the Ctrl-C tests need them to receive SIGINT as a terminal delivers it.
# A handler (unlike an ignore) is reset to the default on exec, so the children get Python's.
signal.signal(signal.SIGINT, signal.default_int_handler)


def run_allibot(
    *args: str, cwd: Path | None = None, timeout: float = 300, **kw
) -> subprocess.CompletedProcess[str]:
    """Run the installed console script; returns the finished process (never raises)."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1", **kw.pop("env", {})}
    return subprocess.run(
        [str(ALLIBOT), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
        **kw,
    )


def assert_user_error(proc: subprocess.CompletedProcess[str], *fragments: str, code: int = 2):
    """A user error: the given exit code, one line on stderr naming the fragments, no traceback."""
    assert proc.returncode == code, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


@pytest.fixture
def cli(tmp_path):
    """Run allibot in a fresh temporary directory."""

    def _run(*args: str, **kw):
        return run_allibot(*args, cwd=kw.pop("cwd", tmp_path), **kw)

    return _run
