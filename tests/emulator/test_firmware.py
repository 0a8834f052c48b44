"""The robot-side protocol logic, driven by a hand-held clock (no pty, no threads)."""

from __future__ import annotations

import pytest

from allibot_cli.emulator.battery import BatteryModel
from allibot_cli.emulator.firmware import SAFE_POSE_CDEG, RobotFirmware
from allibot_cli.link.protocol import (
    ROBOT_TO_HOST,
    FrameDecoder,
    Hello,
    JointTargets,
    RobotInfo,
    Status,
    Stop,
    encode,
)
from allibot_cli.robot import ALLI_BOT

POSE_A = (100, 200, 300, 400, 500, 600, 700, 800, 900, 1000, 1100, 1200)
POSE_B = tuple(-v for v in POSE_A)


class Robot:
    """The firmware plus a decoder for what it transmits."""

    def __init__(self, **kw):
        self.fw = RobotFirmware(0.0, **kw)
        self.decoder = FrameDecoder(accept=ROBOT_TO_HOST)

    def send(self, msg, t: float):
        return self.decoder.feed(b"".join(self.fw.receive(encode(msg), t)))

    def tick(self, t: float):
        return self.decoder.feed(b"".join(self.fw.tick(t)))


def test_status_every_100_ms_from_boot_idle_in_the_safe_pose():
    robot = Robot()
    out = [m for i in range(1, 101) for m in robot.tick(i * 0.01)]  # one second
    assert len(out) == 10 and all(isinstance(m, Status) for m in out)
    assert [m.seq for m in out] == list(range(10))
    assert [m.uptime_ms for m in out] == [100 * i for i in range(1, 11)]
    assert all(m.flags == 0 for m in out)  # idle: not active, no watchdog, no session
    assert robot.fw.servo_targets_cdeg == SAFE_POSE_CDEG
    assert 7.4 < out[-1].battery_v < 8.5


def test_hello_gets_robot_info_describing_the_robot():
    robot = Robot()
    (info,) = robot.send(Hello(40000), 0.01)
    assert isinstance(info, RobotInfo)
    assert info.joint_names == ALLI_BOT.names and info.joint_count == 12
    assert info.watchdog_ms == 500 and info.status_period_ms == 100
    (status,) = robot.tick(0.1)
    assert status.session and status.last_seq == 40000


def test_targets_are_followed_and_clamped_to_the_robots_limits():
    robot = Robot()
    robot.send(Hello(0), 0.0)
    robot.send(JointTargets(1, (9000, -9000) * 6), 0.01)
    limits = [round(v * 100) for v in ALLI_BOT.limit_deg]
    assert robot.fw.servo_targets_cdeg == tuple(
        lim if i % 2 == 0 else -lim for i, lim in enumerate(limits)
    )
    assert robot.fw.mode == "active"


def test_stale_and_duplicate_numbers_are_ignored_across_the_wrap():
    robot = Robot()
    robot.send(Hello(65533), 0.0)
    robot.send(JointTargets(65534, POSE_A), 0.01)
    robot.send(JointTargets(65535, POSE_A), 0.02)
    robot.send(JointTargets(0, POSE_B), 0.03)  # newer: wrap-around
    assert robot.fw.servo_targets_cdeg == POSE_B
    robot.send(JointTargets(65535, POSE_A), 0.04)  # stale, a late radio retry
    robot.send(JointTargets(0, POSE_A), 0.05)  # duplicate number
    assert robot.fw.servo_targets_cdeg == POSE_B
    assert robot.fw.frames_ignored == 2
    kinds = [e.kind for e in robot.fw.events]
    assert kinds.count("ignored") == 2
    (status,) = robot.tick(0.1)
    assert status.last_seq == 0 and status.frames_ignored == 2


def test_watchdog_trips_500_ms_after_the_last_accepted_frame_and_reports_it():
    robot = Robot()
    robot.send(Hello(0), 0.0)
    robot.send(JointTargets(1, POSE_A), 0.2)
    # Replays of an old frame must not keep the robot walking.
    for i in range(4):
        robot.send(JointTargets(1, POSE_A), 0.3 + 0.1 * i)
    robot.tick(0.699)
    assert robot.fw.mode == "active" and robot.fw.servo_targets_cdeg == POSE_A
    out = robot.tick(0.7)
    assert robot.fw.mode == "watchdog" and robot.fw.servo_targets_cdeg == SAFE_POSE_CDEG
    assert out and out[0].watchdog and not out[0].active and out[0].watchdog_trips == 1
    (event,) = [e for e in robot.fw.events if e.kind == "watchdog"]
    assert event.time_s == pytest.approx(0.7)
    # Fresh targets resume.
    robot.send(JointTargets(2, POSE_B), 0.8)
    assert robot.fw.mode == "active" and robot.fw.servo_targets_cdeg == POSE_B


def test_stop_is_acted_on_whatever_its_number_and_reported_at_once():
    robot = Robot()
    robot.send(Hello(100), 0.0)
    robot.send(JointTargets(101, POSE_A), 0.01)
    (status,) = robot.send(Stop(5), 0.02)  # stale number, still a stop
    assert status.stopped and not status.active
    assert robot.fw.servo_targets_cdeg == SAFE_POSE_CDEG
    assert robot.fw.last_seq == 101
    robot.tick(2.0)
    assert robot.fw.watchdog_trips == 0  # stopped: nothing for the watchdog to guard


def test_hello_takes_over_a_standing_robot_but_not_a_walking_one():
    robot = Robot()
    robot.send(Hello(1000), 0.0)
    robot.send(JointTargets(1001, POSE_A), 0.01)
    assert robot.send(Hello(10), 0.02) == []  # another session's stale HELLO: ignored
    robot.tick(0.6)  # the first session falls silent, the watchdog trips
    (_info,) = [m for m in robot.send(Hello(10), 0.65) if isinstance(m, RobotInfo)]
    assert robot.fw.last_seq == 10
    robot.send(JointTargets(11, POSE_B), 0.7)
    assert robot.fw.servo_targets_cdeg == POSE_B


def test_a_corrupted_frame_is_rejected_counted_and_not_acted_on():
    robot = Robot()
    robot.send(Hello(0), 0.0)
    frame = bytearray(encode(JointTargets(1, POSE_A)))
    frame[10] ^= 0x40
    robot.fw.receive(bytes(frame), 0.01)
    assert robot.fw.servo_targets_cdeg == SAFE_POSE_CDEG and robot.fw.mode == "idle"
    assert robot.fw.frames_rejected == 1
    assert any(e.kind == "rejected" for e in robot.fw.events)


def test_battery_drains_faster_walking_and_reports_low():
    idle, walking = BatteryModel(), BatteryModel()
    for _ in range(600):
        idle.update(1.0, walking=False)
        walking.update(1.0, walking=True)
    assert walking.state_of_charge < idle.state_of_charge < 1.0
    robot = Robot(battery=BatteryModel(state_of_charge=0.02))
    (status,) = robot.tick(0.1)
    assert status.low_battery and status.battery_mv < 7000
