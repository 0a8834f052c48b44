"""The robot side of the serial protocol, as the Alli-bot's C firmware implements it.

Written the way a microcontroller main loop runs: bytes go in through :meth:`receive`, time
goes in through :meth:`tick`, and both return the frames the robot transmits. Nothing here
reads a clock or touches a port, so a test can drive it with any clock and the pty runner
(:mod:`allibot_cli.emulator.serial_emulator`) drives it with real bytes in real time.

Rules (``docs/protocol.md``, "Robot behaviour"):

- A frame is *accepted* when it decodes (start byte, version, type, length, CRC) and its
  sequence number is newer than the last accepted one (16-bit wrap-around). Stale and
  duplicate frames are ignored and do not feed the watchdog.
- HELLO is also accepted whatever its number while the robot is not following targets: it
  starts a new session (the sequence filter restarts from it) and is answered by ROBOT_INFO.
- JOINT_TARGETS: clamp to the robot's own limits, follow them, arm the watchdog.
- STOP: go to the safe pose, whatever its sequence number (stopping is always safe).
- Watchdog: while following targets, 500 ms without an accepted frame sends the servos to
  the safe pose (all joints 0) and reports it; the next accepted JOINT_TARGETS resumes.
- STATUS every 100 ms, and at once after a STOP or a watchdog trip.

Thread safety: one thread calls :meth:`receive` and :meth:`tick`; other threads may read
:attr:`servo_targets_cdeg` (a tuple, replaced whole) and :attr:`mode` at any time.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from allibot_cli.emulator.battery import BatteryModel
from allibot_cli.link.protocol import (
    FLAG_ACTIVE,
    FLAG_LOW_BATTERY,
    FLAG_SESSION,
    FLAG_STOPPED,
    FLAG_WATCHDOG,
    HOST_TO_ROBOT,
    FrameDecoder,
    Hello,
    JointTargets,
    Message,
    RobotInfo,
    Status,
    Stop,
    encode,
)
from allibot_cli.link.sequence import SequenceFilter, seq_next
from allibot_cli.robot import ALLI_BOT, N_JOINTS, JointMap

SAFE_POSE_CDEG: tuple[int, ...] = (0,) * N_JOINTS
WATCHDOG_S = 0.5
STATUS_PERIOD_S = 0.1

MODES = ("idle", "active", "stopped", "watchdog")
# Times are float seconds; a C firmware counts whole milliseconds. Compare with a tolerance
# so that 0.2 s + 0.5 s of silence trips the watchdog at 0.7 s, as it would there.
_EPS_S = 1e-9
_MODE_FLAG = {"idle": 0, "active": FLAG_ACTIVE, "stopped": FLAG_STOPPED, "watchdog": FLAG_WATCHDOG}


@dataclass(frozen=True)
class FirmwareEvent:
    """One line of the robot's log. ``kind``: hello, targets, stop, ignored, rejected, watchdog."""

    time_s: float
    kind: str
    seq: int | None = None
    detail: str = ""
    targets_cdeg: tuple[int, ...] | None = None  # what the servos were told, for "targets"

    def __str__(self) -> str:
        seq = "" if self.seq is None else f" seq={self.seq}"
        return f"{self.time_s:10.3f} {self.kind}{seq} {self.detail}".rstrip()


class RobotFirmware:
    """The Alli-bot's protocol handler: decoder, sequence rules, watchdog, status, battery."""

    def __init__(
        self,
        now_s: float,
        *,
        robot_name: str = "Alli-bot",
        joint_map: JointMap = ALLI_BOT,
        watchdog_s: float = WATCHDOG_S,
        status_period_s: float = STATUS_PERIOD_S,
        battery: BatteryModel | None = None,
        on_event: Callable[[FirmwareEvent], None] | None = None,
        log_size: int = 20000,
    ):
        self.robot_name = robot_name
        self.joint_map = joint_map
        self.watchdog_s = watchdog_s
        self.status_period_s = status_period_s
        self.battery = battery or BatteryModel()
        self.on_event = on_event
        self.events: deque[FirmwareEvent] = deque(maxlen=log_size)

        self._limits_cdeg = tuple(round(v * 100) for v in joint_map.limit_deg)
        self._decoder = FrameDecoder(accept=HOST_TO_ROBOT)
        self._filter = SequenceFilter()
        self._boot_s = now_s
        self._last_tick_s = now_s
        self._last_accepted_s = now_s
        self._status_slot = 1  # STATUS n is due at boot + n periods
        self._next_status_s = self._slot_time(1)
        self._tx_seq = 0
        self._rejected_seen = 0

        self.mode = "idle"
        self.session = False
        self.servo_targets_cdeg: tuple[int, ...] = SAFE_POSE_CDEG
        self.watchdog_trips = 0
        self.frames_accepted = 0
        self.frames_ignored = 0

    # -- what the servos do -------------------------------------------------------------------

    @property
    def servo_targets_rad(self) -> np.ndarray:
        return np.radians(np.asarray(self.servo_targets_cdeg, dtype=float) / 100.0)

    @property
    def frames_rejected(self) -> int:
        return self._decoder.stats.rejected

    @property
    def last_seq(self) -> int | None:
        return self._filter.last

    # -- the main loop ------------------------------------------------------------------------

    def receive(self, data: bytes, now_s: float) -> list[bytes]:
        """Bytes from the serial port at ``now_s``; returns the frames to transmit in reply."""
        out = self.tick(now_s)
        for msg in self._decoder.feed(data):
            out += self._handle(msg, now_s)
        rejected = self._decoder.stats.rejected
        if rejected != self._rejected_seen:
            self._log(now_s, "rejected", detail=f"{rejected - self._rejected_seen} bad frame(s)")
            self._rejected_seen = rejected
        return out

    def tick(self, now_s: float) -> list[bytes]:
        """Let time pass to ``now_s``: battery, watchdog, periodic STATUS."""
        out: list[bytes] = []
        self.battery.update(now_s - self._last_tick_s, walking=self.mode == "active")
        self._last_tick_s = max(self._last_tick_s, now_s)
        if self.mode == "active" and now_s - self._last_accepted_s >= self.watchdog_s - _EPS_S:
            self.mode = "watchdog"
            self.servo_targets_cdeg = SAFE_POSE_CDEG
            self.watchdog_trips += 1
            silent_ms = 1000 * (now_s - self._last_accepted_s)
            self._log(now_s, "watchdog", detail=f"no valid frame for {silent_ms:.0f} ms, safe pose")
            out.append(self._status(now_s))
        if now_s >= self._next_status_s - _EPS_S:
            out.append(self._status(now_s))
            self._status_slot += 1
            if self._slot_time(self._status_slot) <= now_s:  # a stalled loop: do not burst
                self._status_slot = (
                    math.floor((now_s - self._boot_s) / self.status_period_s + 1e-6) + 1
                )
            self._next_status_s = self._slot_time(self._status_slot)
        return out

    def _slot_time(self, n: int) -> float:
        return self._boot_s + n * self.status_period_s

    def next_deadline_s(self) -> float:
        """When :meth:`tick` next has something to do (a status, or the watchdog)."""
        deadline = self._next_status_s
        if self.mode == "active":
            deadline = min(deadline, self._last_accepted_s + self.watchdog_s)
        return deadline

    # -- message handling ---------------------------------------------------------------------

    def _handle(self, msg: Message, now_s: float) -> list[bytes]:
        if isinstance(msg, Stop):
            if self._filter.accept(msg.seq):
                self._last_accepted_s = now_s
            self.frames_accepted += 1
            self.mode = "stopped"
            self.servo_targets_cdeg = SAFE_POSE_CDEG
            self._log(now_s, "stop", msg.seq, "safe pose")
            return [self._status(now_s)]

        if isinstance(msg, Hello) and self.mode != "active":
            self._filter.reset(msg.seq)
        elif not self._filter.accept(msg.seq):
            self.frames_ignored += 1
            why = self._filter.classify(msg.seq)
            self._log(now_s, "ignored", msg.seq, f"{why} {type(msg).__name__}")
            return []
        self.frames_accepted += 1
        self._last_accepted_s = now_s

        if isinstance(msg, Hello):
            self.session = True
            self._log(now_s, "hello", msg.seq, "session started")
            return [self._robot_info()]
        if isinstance(msg, JointTargets):
            clamped = tuple(
                max(-lim, min(lim, v))
                for v, lim in zip(msg.targets_cdeg, self._limits_cdeg, strict=True)
            )
            resumed = self.mode != "active"
            self.mode = "active"
            self.servo_targets_cdeg = clamped
            self._log(now_s, "targets", msg.seq, "following" if resumed else "", clamped)
        return []

    # -- transmitting -------------------------------------------------------------------------

    def _next_tx_seq(self) -> int:
        seq = self._tx_seq
        self._tx_seq = seq_next(seq)
        return seq

    def _robot_info(self) -> bytes:
        return encode(
            RobotInfo(
                self._next_tx_seq(),
                robot_name=self.robot_name,
                joint_names=self.joint_map.names,
                limits_cdeg=self._limits_cdeg,
                watchdog_ms=round(self.watchdog_s * 1000),
                status_period_ms=round(self.status_period_s * 1000),
            )
        )

    def status(self, now_s: float) -> Status:
        flags = _MODE_FLAG[self.mode]
        if self.session:
            flags |= FLAG_SESSION
        if self.battery.low:
            flags |= FLAG_LOW_BATTERY
        return Status(
            seq=self._tx_seq,
            last_seq=self._filter.last or 0,
            flags=flags,
            battery_mv=self.battery.voltage_mv,
            watchdog_trips=self.watchdog_trips & 0xFFFF,
            frames_accepted=self.frames_accepted & 0xFFFF,
            frames_ignored=self.frames_ignored & 0xFFFF,
            frames_rejected=self.frames_rejected & 0xFFFF,
            uptime_ms=math.floor(1000 * (now_s - self._boot_s)) & 0xFFFFFFFF,
        )

    def _status(self, now_s: float) -> bytes:
        frame = encode(self.status(now_s))
        self._next_tx_seq()
        return frame

    def _log(self, now_s, kind, seq=None, detail="", targets=None) -> None:
        event = FirmwareEvent(now_s - self._boot_s, kind, seq, detail, targets)
        self.events.append(event)
        if self.on_event is not None:
            self.on_event(event)
