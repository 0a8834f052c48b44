"""A pseudo-terminal that a host opens like a serial port (pyserial, minicom, screen).

The emulator keeps the master end; the slave's path (``/dev/pts/N``) is what the host opens,
optionally through a symlink at a path of the user's choosing. The slave is put in raw mode
so that no line discipline (echo, CR/LF translation, XON/XOFF) touches the bytes before
the host's pyserial configures it. A pty ignores baud: pacing is :mod:`paced_line`'s job.
"""

from __future__ import annotations

import contextlib
import errno
import os
import tty
from pathlib import Path

from allibot_cli.errors import UsageError


class PtyDevice:
    def __init__(self, link_path: str | Path | None = None):
        master, slave = os.openpty()
        tty.setraw(slave)
        self.path = os.ttyname(slave)
        # Holding the slave open would let our own writes pile up unread while no host is
        # connected; closed, reads report EIO instead, which tells us the host is away.
        os.close(slave)
        os.set_blocking(master, False)
        self.fd = master
        self.link_path: Path | None = None
        self._tx_backlog = bytearray()
        if link_path is not None:
            try:
                self._link(Path(link_path))
            except BaseException:
                os.close(master)
                raise

    def _link(self, link: Path) -> None:
        if link.is_symlink():
            link.unlink()  # a stale link from an earlier run
        elif link.exists():
            raise UsageError(f"--serial {link}: exists and is not a symlink; choose a free path")
        try:
            link.symlink_to(self.path)
        except OSError as exc:
            raise UsageError(f"--serial {link}: cannot create the link ({exc.strerror})") from None
        self.link_path = link

    @property
    def host_path(self) -> str:
        """The path a host should open: the symlink if there is one, else the pty itself."""
        return str(self.link_path) if self.link_path else self.path

    def read(self) -> bytes | None:
        """Bytes the host wrote (possibly empty); None while no host has the port open."""
        try:
            return os.read(self.fd, 4096)
        except BlockingIOError:
            return b""
        except OSError as exc:
            if exc.errno == errno.EIO:
                return None
            raise

    def write(self, data: bytes) -> None:
        """Queue ``data`` for the host; what the pty cannot take now is kept for later."""
        self._tx_backlog += data
        if len(self._tx_backlog) > 1 << 16:  # nobody is reading: behave like a full UART FIFO
            del self._tx_backlog[: len(self._tx_backlog) - (1 << 16)]
        self.flush()

    def flush(self) -> None:
        while self._tx_backlog:
            try:
                sent = os.write(self.fd, self._tx_backlog)
            except (BlockingIOError, InterruptedError):
                return
            except OSError as exc:
                if exc.errno == errno.EIO:
                    return
                raise
            del self._tx_backlog[:sent]

    def discard_backlog(self) -> None:
        self._tx_backlog.clear()

    def close(self) -> None:
        if self.fd < 0:
            return
        os.close(self.fd)
        self.fd = -1
        if self.link_path is not None:
            with contextlib.suppress(OSError):
                if self.link_path.is_symlink() and os.readlink(self.link_path) == self.path:
                    self.link_path.unlink()

    def __enter__(self) -> PtyDevice:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
