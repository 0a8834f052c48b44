"""The host end of the serial link: pyserial on a device path or any pyserial URL.

An XBee pair in transparent mode is a plain serial port: whatever is written to one module
comes out of the other. Configure both modules for the same baud (``ATBD``), leave them in
transparent mode (``ATAP0``) and open the local one here (``/dev/ttyUSB0``, ``COM3``, or a
pyserial URL such as ``socket://host:port`` or ``rfc2217://host:port``). The radio sends each
``write`` as one packet and may retry it, which is why every frame goes out in exactly one
``write`` call and carries a sequence number the robot uses to drop late repeats.

A reader thread decodes what the robot sends (ROBOT_INFO, STATUS) and keeps the newest status
and when it arrived; :meth:`SerialLink.link_lost` is true after ``link_timeout_s`` (1 s)
without a fresh STATUS.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any

import numpy as np

from allibot_cli.errors import BackendError, UsageError
from allibot_cli.link.protocol import (
    JOINT_TARGETS_FRAME_LEN,
    PROTOCOL_VERSION,
    ROBOT_TO_HOST,
    FrameDecoder,
    Hello,
    JointTargets,
    Message,
    RobotInfo,
    Status,
    Stop,
    encode,
)
from allibot_cli.link.sequence import SEQ_MASK, SequenceFilter, seq_next
from allibot_cli.robot import ALLI_BOT, N_JOINTS, JointMap

LINK_TIMEOUT_S = 1.0
WATCHDOG_S = 0.5
STANDARD_BAUDS = (9600, 19200, 38400, 57600, 115200, 230400)
# Leave a tenth of the line free: STOP and HELLO frames, and the radio's own timing jitter.
LINE_HEADROOM = 0.9


class LinkError(BackendError):
    """The robot does not answer, or the port fails while running."""


def line_bytes_per_s(baud: int) -> float:
    """What a serial line at ``baud`` carries with 8N1 framing (10 bits per byte)."""
    return baud / 10.0


def max_command_rate_hz(baud: int, frame_bytes: int = JOINT_TARGETS_FRAME_LEN) -> int:
    return math.floor(line_bytes_per_s(baud) * LINE_HEADROOM / frame_bytes)


def check_command_rate(
    baud: int, rate_hz: float, frame_bytes: int = JOINT_TARGETS_FRAME_LEN, joints: int = N_JOINTS
) -> None:
    """Refuse a command rate the line cannot carry, or one too slow for the watchdog."""
    if not isinstance(baud, int) or baud <= 0:
        raise UsageError(f"--baud {baud!r} must be a positive whole number, e.g. 57600")
    if not math.isfinite(rate_hz) or rate_hz <= 0:
        raise UsageError(f"--command-rate-hz {rate_hz:g} must be a positive number of Hz")
    min_rate = 2.0 / WATCHDOG_S  # two frames per watchdog period, so one loss is survived
    if rate_hz < min_rate:
        raise UsageError(
            f"--command-rate-hz {rate_hz:g} is too slow: the robot's watchdog stops it after "
            f"{WATCHDOG_S * 1000:.0f} ms without a frame; use at least {min_rate:g} Hz"
        )
    needed = rate_hz * frame_bytes
    usable = line_bytes_per_s(baud) * LINE_HEADROOM
    if needed <= usable:
        return
    best = max_command_rate_hz(baud, frame_bytes)
    faster = [b for b in STANDARD_BAUDS if line_bytes_per_s(b) * LINE_HEADROOM >= needed]
    raise_baud = f"raise --baud to ≥ {faster[0]}" if faster else "raise --baud"
    lower = f"lower --command-rate-hz to ≤ {best}" if best >= min_rate else "lower the rate"
    raise UsageError(
        f"{joints} joints at {rate_hz:g} Hz needs {needed:,.0f} bytes/s, more than {baud} baud "
        f"carries ({line_bytes_per_s(baud):,.0f} bytes/s, {usable:,.0f} usable with "
        f"{1 - LINE_HEADROOM:.0%} headroom); {lower} or {raise_baud}"
    )


class SerialLink:
    """Host side of the protocol. Thread-safe: any thread may send; one reader thread receives.

    Use as a context manager, or :meth:`open` / :meth:`close`. Sequence numbers start at
    ``first_seq`` (0 by default) and go up by one per frame sent, wrapping at 65536.
    """

    def __init__(
        self,
        url: str,
        *,
        baud: int = 57600,
        first_seq: int = 0,
        link_timeout_s: float = LINK_TIMEOUT_S,
        joint_map: JointMap = ALLI_BOT,
        clock: Callable[[], float] = time.monotonic,
        sent_log_size: int = 100_000,
    ):
        self.url = url
        self.baud = baud
        self.link_timeout_s = link_timeout_s
        self.joint_map = joint_map
        self._clock = clock
        self._seq = first_seq & SEQ_MASK
        self._serial: Any = None
        self._write_lock = threading.Lock()
        self._state = threading.Condition()
        self._reader: threading.Thread | None = None
        self._closing = threading.Event()
        self._decoder = FrameDecoder(accept=ROBOT_TO_HOST)
        self._robot_seq = SequenceFilter()
        self._opened_s = math.nan
        self.reader_error: str | None = None
        self.robot_info: RobotInfo | None = None
        self.status: Status | None = None
        self.status_time_s: float | None = None
        self.statuses_received = 0
        self.frames_sent = 0
        self.bytes_sent = 0
        # (time written, message) for every frame sent: the run's record of commands.
        self.sent: deque[tuple[float, Message]] = deque(maxlen=sent_log_size)

    # -- opening and closing ------------------------------------------------------------------

    def open(self) -> SerialLink:
        import serial

        try:
            self._serial = serial.serial_for_url(
                self.url, baudrate=self.baud, timeout=0.02, write_timeout=1.0
            )
        except (serial.SerialException, ValueError, OSError) as exc:
            raise UsageError(f"--serial {self.url}: cannot open the serial port ({exc})") from None
        self._serial_exceptions = (serial.SerialException, OSError)
        self._opened_s = self._clock()
        self._closing.clear()
        self._reader = threading.Thread(target=self._read_loop, name="serial-link-reader")
        self._reader.daemon = True
        self._reader.start()
        return self

    def close(self) -> None:
        self._closing.set()
        if self._reader is not None:
            self._reader.join(timeout=1.0)
            self._reader = None
        if self._serial is not None:
            try:
                self._serial.close()
            finally:
                self._serial = None

    def __enter__(self) -> SerialLink:
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    # -- sending ------------------------------------------------------------------------------

    @property
    def next_seq(self) -> int:
        return self._seq

    def _send(self, make: Callable[[int], Message]) -> Message:
        with self._write_lock:
            msg = make(self._seq)
            written_at = self._clock()
            self._write(encode(msg))
            self._seq = seq_next(self._seq)
            self.sent.append((written_at, msg))
        return msg

    def _write(self, frame: bytes) -> None:
        if self._serial is None:
            raise LinkError(f"serial port {self.url} is not open")
        try:
            self._serial.write(frame)  # one frame, one write: one radio packet
        except self._serial_exceptions as exc:
            raise LinkError(f"writing to {self.url} failed ({exc})") from None
        self.frames_sent += 1
        self.bytes_sent += len(frame)

    def write_frame(self, frame: bytes) -> None:
        """Write bytes as they are, in one call (a replayed or hand-made frame)."""
        with self._write_lock:
            self._write(frame)

    def send_joint_targets(self, joint_targets_rad: np.ndarray) -> JointTargets:
        """Clamp the 12 servo targets (rad) to the robot's limits and send them."""
        q = self.joint_map.clamp(np.asarray(joint_targets_rad, dtype=float))
        msg = self._send(lambda seq: JointTargets.from_radians(seq, q))
        assert isinstance(msg, JointTargets)
        return msg

    def send_stop(self, times: int = 3, interval_s: float = 0.01) -> int:
        """Send STOP ``times`` times (any one arriving stops the robot); return how many went.

        Best effort, for safety paths: a failed write does not stop the other attempts, and
        LinkError is raised only if none of them could be written.
        """
        written, error = 0, None
        for i in range(times):
            if i:
                time.sleep(interval_s)
            try:
                self._send(Stop)
                written += 1
            except LinkError as exc:
                error = exc
        if not written and error is not None:
            raise error
        return written

    def hello(self, timeout_s: float = 2.0, interval_s: float = 0.1) -> RobotInfo:
        """Start a session: send HELLO until ROBOT_INFO comes back.

        A robot still following another session's targets takes the HELLO only once that
        session stops or its watchdog trips (500 ms of silence); hence the retries.
        """
        with self._state:
            self.robot_info = None
        deadline = self._clock() + timeout_s
        while True:
            self._send(Hello)
            with self._state:
                self._state.wait_for(
                    lambda: self.robot_info is not None,
                    timeout=max(0.0, min(interval_s, deadline - self._clock())),
                )
                if self.robot_info is not None:
                    return self._check_robot(self.robot_info)
            if self._clock() >= deadline:
                why = f"; reader stopped: {self.reader_error}" if self.reader_error else ""
                raise LinkError(
                    f"no answer from the robot on {self.url} within {timeout_s:g} s: is it on, "
                    f"and are both radios set to {self.baud} baud?{why}"
                )

    def _check_robot(self, info: RobotInfo) -> RobotInfo:
        """Refuse a robot that would read our 12-vectors differently."""
        if info.protocol_version != PROTOCOL_VERSION:
            raise LinkError(
                f"the robot on {self.url} speaks protocol version {info.protocol_version}; "
                f"this allibot speaks version {PROTOCOL_VERSION}"
            )
        if tuple(info.joint_names) != tuple(self.joint_map.names):
            raise LinkError(
                f"the robot on {self.url} reports joint order {', '.join(info.joint_names)}; "
                f"allibot sends {', '.join(self.joint_map.names)}"
            )
        return info

    # -- receiving ----------------------------------------------------------------------------

    def _read_loop(self) -> None:
        ser = self._serial
        while not self._closing.is_set():
            try:
                data = ser.read(max(1, ser.in_waiting))
            except self._serial_exceptions as exc:
                if not self._closing.is_set():
                    self.reader_error = str(exc)
                return
            if data:
                now = self._clock()
                for msg in self._decoder.feed(data):
                    self._received(msg, now)

    def _received(self, msg: Message, now: float) -> None:
        with self._state:
            if isinstance(msg, RobotInfo):
                self._robot_seq.reset(msg.seq)  # a new session, or the robot rebooted
                self.robot_info = msg
            elif isinstance(msg, Status) and self._robot_seq.accept(msg.seq):
                self.status = msg
                self.status_time_s = now
                self.statuses_received += 1
            self._state.notify_all()

    @property
    def frames_rejected(self) -> int:
        return self._decoder.stats.rejected

    def seconds_since_status(self, now: float | None = None) -> float:
        """Since the last fresh STATUS (or since opening, if none has come yet)."""
        now = self._clock() if now is None else now
        since = self.status_time_s if self.status_time_s is not None else self._opened_s
        return now - since

    def link_lost(self, now: float | None = None) -> bool:
        """No fresh STATUS for ``link_timeout_s``, or the port itself has failed."""
        return self.reader_error is not None or self.seconds_since_status(now) > self.link_timeout_s

    def wait_for_status(
        self, predicate: Callable[[Status], bool], timeout_s: float
    ) -> Status | None:
        """The first fresh status (from now on, or the current one) satisfying ``predicate``."""
        with self._state:
            ok = self._state.wait_for(
                lambda: self.status is not None and predicate(self.status), timeout=timeout_s
            )
            return self.status if ok else None
