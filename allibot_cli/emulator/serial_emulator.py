"""The virtual Alli-bot's serial side: the firmware behind a pty, in real time.

Bytes the host writes to the pty go through the emulated radio (fault injection, one packet
per frame), then a UART paced to the configured baud, into :class:`RobotFirmware`; the
frames the firmware transmits take the same path back. The loop runs in one thread and
wakes exactly when something is due: a byte arriving, a STATUS, the watchdog.

A plant (the PyBullet robot, later) reads :meth:`SerialEmulator.servo_targets_rad` at its
own pace; :meth:`events` is the robot's log.
"""

from __future__ import annotations

import heapq
import itertools
import select
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from allibot_cli.emulator.faults import FaultCounts, FaultInjector, FaultSpec, RadioPacketiser
from allibot_cli.emulator.firmware import FirmwareEvent, RobotFirmware
from allibot_cli.emulator.paced_line import PacedLine
from allibot_cli.emulator.pty_device import PtyDevice

_MAX_WAIT_S = 0.05
_NO_HOST_POLL_S = 0.01


class SerialEmulator:
    """A robot firmware on a pty. Use as a context manager, or :meth:`start` / :meth:`close`."""

    def __init__(
        self,
        *,
        baud: int = 57600,
        faults: FaultSpec | None = None,
        seed: int = 0,
        link_path: str | Path | None = None,
        on_event: Callable[[FirmwareEvent], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
        **firmware_options,
    ):
        self.baud = baud
        self.faults = faults or FaultSpec()
        self.seed = seed
        self._clock = clock
        self.boot_s = clock()
        self.firmware = RobotFirmware(self.boot_s, on_event=on_event, **firmware_options)
        self.device = PtyDevice(link_path)
        # Separate streams per direction, so a fault in one does not shift the other's draws.
        self._faults_in = FaultInjector(self.faults, seed=seed * 2 + 1)
        self._faults_out = FaultInjector(self.faults, seed=seed * 2 + 2)
        self._packetiser = RadioPacketiser()
        self._line_in = PacedLine(baud)
        self._line_out = PacedLine(baud)
        self._delayed_in: list[tuple[float, int, bytes]] = []
        self._delayed_out: list[tuple[float, int, bytes]] = []
        self._order = itertools.count()
        # The XBee's packetisation timeout: three character times of silence end a packet.
        self._quiet_s = max(3 * 10 / baud, 0.005)
        self._last_rx_s = self.boot_s
        self._link_up = True
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # -- public -------------------------------------------------------------------------------

    @property
    def path(self) -> str:
        """What the host opens (the symlink when one was asked for)."""
        return self.device.host_path

    def start(self) -> SerialEmulator:
        self._thread = threading.Thread(target=self.serve_forever, name="serial-emulator")
        self._thread.daemon = True
        self._thread.start()
        return self

    def serve_forever(self) -> None:
        """Run the loop in this thread until :meth:`close` (or :meth:`shutdown`) is called."""
        while not self._stop.is_set():
            now = self._clock()
            host_present = self._step(now)
            wait = min(max(self._next_wake_s() - self._clock(), 0.0), _MAX_WAIT_S)
            if host_present:
                select.select([self.device.fd], [], [], wait)
            else:
                self._stop.wait(min(wait, _NO_HOST_POLL_S))

    def shutdown(self) -> None:
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)

    def close(self) -> None:
        self.shutdown()
        self.device.close()

    def __enter__(self) -> SerialEmulator:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    def cut_link(self) -> None:
        """The radio goes out of range: nothing gets through, either way, until restored."""
        with self._lock:
            self._link_up = False

    def restore_link(self) -> None:
        with self._lock:
            self._link_up = True

    def servo_targets_rad(self) -> np.ndarray:
        return self.firmware.servo_targets_rad

    def events(self) -> list[FirmwareEvent]:
        """A snapshot of the robot's log."""
        with self._lock:
            return list(self.firmware.events)

    def fault_counts(self) -> tuple[FaultCounts, FaultCounts]:
        """(host to robot, robot to host)."""
        return self._faults_in.counts, self._faults_out.counts

    def locked(self):
        """Hold this while reading several firmware attributes that must agree."""
        return self._lock

    # -- the loop -----------------------------------------------------------------------------

    def _step(self, now: float) -> bool:
        data = self.device.read()
        with self._lock:
            if data:
                self._last_rx_s = now
                for packet in self._packetiser.feed(data):
                    self._radio_in(packet, now)
            elif self._packetiser.pending and now - self._last_rx_s >= self._quiet_s:
                for packet in self._packetiser.flush():
                    self._radio_in(packet, now)
            self._release(self._delayed_in, self._line_in, now)
            received = self._line_in.pop_due(now)
            replies = self.firmware.receive(received, now) if received else []
            replies += self.firmware.tick(now)
            for frame in replies:
                if self._link_up:
                    for at, packet in self._faults_out.apply(frame, now):
                        heapq.heappush(self._delayed_out, (at, next(self._order), packet))
            self._release(self._delayed_out, self._line_out, now)
            outgoing = self._line_out.pop_due(now)
        host_present = data is not None
        if not host_present:
            # Nobody is listening: a real UART's bytes are simply gone. Whatever the pty
            # would not take must not reach a host that connects later as stale STATUS.
            self.device.discard_backlog()
        elif outgoing:
            self.device.write(outgoing)
        else:
            self.device.flush()
        return host_present

    def _radio_in(self, packet: bytes, now: float) -> None:
        if not self._link_up:
            return
        for at, arriving in self._faults_in.apply(packet, now):
            heapq.heappush(self._delayed_in, (at, next(self._order), arriving))

    @staticmethod
    def _release(heap: list, line: PacedLine, now: float) -> None:
        while heap and heap[0][0] <= now:
            at, _, packet = heapq.heappop(heap)
            line.push(packet, at)

    def _next_wake_s(self) -> float:
        with self._lock:
            times = [self.firmware.next_deadline_s()]
            for line in (self._line_in, self._line_out):
                due = line.next_due_s()
                if due is not None:
                    times.append(due)
            for heap in (self._delayed_in, self._delayed_out):
                if heap:
                    times.append(heap[0][0])
            if self._packetiser.pending:
                times.append(self._last_rx_s + self._quiet_s)
        return min(times)
