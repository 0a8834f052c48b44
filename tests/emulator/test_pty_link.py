"""Host SerialLink and the firmware emulator talking through a real pseudo-terminal."""

from __future__ import annotations

import time

import numpy as np
import pytest

from allibot_cli.emulator.faults import FaultSpec
from allibot_cli.emulator.serial_emulator import SerialEmulator
from allibot_cli.errors import UsageError
from allibot_cli.link.protocol import JointTargets, Stop, encode
from allibot_cli.link.serial_link import LinkError, SerialLink
from allibot_cli.robot import ALLI_BOT, N_JOINTS, JointMap

BAUD = 115200


def pose(i: int) -> np.ndarray:
    """A distinct, in-limits pose per index (radians)."""
    return np.radians(np.full(N_JOINTS, (i % 60) * 0.5 - 15.0))


def targets_received(emulator: SerialEmulator):
    return [e for e in emulator.events() if e.kind == "targets"]


def wait_until(predicate, timeout_s: float = 2.0, poll_s: float = 0.005) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll_s)
    return predicate()


@pytest.fixture
def rig():
    with SerialEmulator(baud=BAUD) as emulator, SerialLink(emulator.path, baud=BAUD) as link:
        yield emulator, link


def test_hello_gets_the_robots_description(rig):
    emulator, link = rig
    info = link.hello(timeout_s=1.0)
    assert info.robot_name == "Alli-bot" and info.joint_count == 12
    assert info.joint_names[4:6] == ("hip_1", "knee_1")
    status = link.wait_for_status(lambda s: s.session, timeout_s=0.5)
    assert status is not None and status.last_seq == 0
    assert [e.kind for e in emulator.events()][:1] == ["hello"]


def test_joint_targets_arrive_in_order_and_intact(rig):
    emulator, link = rig
    link.hello(timeout_s=1.0)
    sent = []
    for i in range(25):
        sent.append(link.send_joint_targets(pose(i)))
        time.sleep(0.01)
    assert wait_until(lambda: len(targets_received(emulator)) == 25)
    got = targets_received(emulator)
    assert [e.seq for e in got] == [m.seq for m in sent] == list(range(1, 26))
    assert [e.targets_cdeg for e in got] == [m.targets_cdeg for m in sent]
    assert np.allclose(emulator.servo_targets_rad(), pose(24), atol=1e-4)


def test_out_of_limit_targets_are_clamped_before_they_are_sent(rig):
    emulator, link = rig
    link.hello(timeout_s=1.0)
    msg = link.send_joint_targets(np.radians(np.full(N_JOINTS, 90.0)))
    assert max(msg.targets_cdeg) == 4500 and msg.targets_cdeg[5] == 3500  # hip 45, knee 35
    assert wait_until(lambda: emulator.firmware.servo_targets_cdeg == msg.targets_cdeg)


def test_stale_and_duplicate_frames_are_ignored_across_the_wrap():
    with (
        SerialEmulator(baud=BAUD) as emulator,
        SerialLink(emulator.path, baud=BAUD, first_seq=65532) as link,
    ):
        link.hello(timeout_s=1.0)  # seq 65532
        sent = [link.send_joint_targets(pose(i)) for i in range(5)]  # 65533 .. 1
        assert [m.seq for m in sent] == [65533, 65534, 65535, 0, 1]
        assert wait_until(lambda: len(targets_received(emulator)) == 5)
        # A late radio retry of the frame before the wrap, and a duplicate of the newest one,
        # both with different contents: neither may move the robot.
        link.write_frame(encode(JointTargets(65535, (1234,) * N_JOINTS)))
        link.write_frame(encode(JointTargets(1, (-1234,) * N_JOINTS)))
        assert wait_until(lambda: emulator.firmware.frames_ignored == 2)
        assert emulator.firmware.servo_targets_cdeg == sent[-1].targets_cdeg
        status = link.wait_for_status(lambda s: s.frames_ignored == 2, timeout_s=0.5)
        assert status is not None and status.last_seq == 1
        assert [e.detail for e in emulator.events() if e.kind == "ignored"] == [
            "stale JointTargets",
            "duplicate JointTargets",
        ]


def test_watchdog_trips_after_500_ms_of_silence_and_the_status_shows_it(rig):
    emulator, link = rig
    link.hello(timeout_s=1.0)
    link.send_joint_targets(pose(10))
    silent_from = link.sent[-1][0]
    status = link.wait_for_status(lambda s: s.active, timeout_s=0.5)
    assert status is not None and not status.watchdog
    status = link.wait_for_status(lambda s: s.watchdog, timeout_s=1.5)
    seen_after = time.monotonic() - silent_from
    assert status is not None and status.watchdog_trips == 1 and not status.active
    assert 0.5 < seen_after < 0.7  # the trip is reported at once, not at the next status
    (trip,) = [e for e in emulator.events() if e.kind == "watchdog"]
    (accepted,) = targets_received(emulator)
    assert 0.5 <= trip.time_s - accepted.time_s < 0.56
    assert emulator.firmware.servo_targets_cdeg == (0,) * N_JOINTS


def test_host_detects_link_loss_after_1_s_without_status_and_the_robot_stops(rig):
    emulator, link = rig
    link.hello(timeout_s=1.0)
    for i in range(5):
        link.send_joint_targets(pose(i))
        time.sleep(0.02)
    assert link.wait_for_status(lambda s: s.active, timeout_s=0.5)
    assert not link.link_lost()
    emulator.cut_link()
    cut_at = time.monotonic()
    for i in range(200):  # the host keeps streaming into the void
        link.send_joint_targets(pose(i))
        if link.link_lost():
            break
        time.sleep(0.01)
    lost_after = time.monotonic() - cut_at
    assert link.link_lost()
    assert link.seconds_since_status() >= 1.0 and 0.95 < lost_after < 1.4
    assert emulator.firmware.mode == "watchdog"  # the robot stopped itself meanwhile
    assert any(e.kind == "watchdog" and "safe pose" in e.detail for e in emulator.events())
    emulator.restore_link()
    assert wait_until(lambda: not link.link_lost(), timeout_s=0.5)


def test_stop_is_acted_on_and_reported(rig):
    emulator, link = rig
    link.hello(timeout_s=1.0)
    link.send_joint_targets(pose(20))
    assert link.wait_for_status(lambda s: s.active, timeout_s=0.5)
    t0 = time.monotonic()
    link.send_stop()
    status = link.wait_for_status(lambda s: s.stopped, timeout_s=0.5)
    assert status is not None and time.monotonic() - t0 < 0.1  # at once, not at the next tick
    assert emulator.firmware.servo_targets_cdeg == (0,) * N_JOINTS
    assert wait_until(lambda: [e.kind for e in emulator.events()].count("stop") == 3)
    assert sum(isinstance(m, Stop) for _, m in link.sent) == 3


def test_the_emulator_paces_bytes_to_the_configured_baud():
    baud, frames = 9600, 15
    with SerialEmulator(baud=baud) as emulator, SerialLink(emulator.path, baud=baud) as link:
        link.hello(timeout_s=1.0)
        start = time.monotonic()
        for i in range(frames):  # far faster than 9600 baud can carry
            link.send_joint_targets(pose(i))
        assert wait_until(lambda: len(targets_received(emulator)) == frames, timeout_s=3.0)
        took = emulator.boot_s + targets_received(emulator)[-1].time_s - start
    wire_time = frames * 32 * 10 / baud  # 0.5 s
    assert wire_time * 0.97 < took < wire_time + 0.3


@pytest.mark.slow
def test_with_faults_the_stream_gets_through_and_no_corrupted_frame_is_acted_on():
    faults = FaultSpec.parse("drop=0.05,dup=0.05,corrupt=0.01,delay=0.02")
    with (
        SerialEmulator(baud=BAUD, faults=faults, seed=7) as emulator,
        SerialLink(emulator.path, baud=BAUD) as link,
    ):
        link.hello(timeout_s=2.0)
        sent = {}
        for i in range(600):  # 3 s at 200 Hz
            msg = link.send_joint_targets(pose(i))
            sent[msg.seq] = msg.targets_cdeg
            time.sleep(0.005)
        time.sleep(0.2)  # let delayed frames land
        final_status = link.status
        link.send_stop()
        assert link.wait_for_status(lambda s: s.stopped, timeout_s=1.0)
        events = emulator.events()
        into_robot, out_of_robot = emulator.fault_counts()

    got = [e for e in events if e.kind == "targets"]
    # Every frame the robot acted on is exactly a frame the host sent, in increasing order.
    assert all(sent[e.seq] == e.targets_cdeg for e in got)
    assert [e.seq for e in got] == sorted({e.seq for e in got})
    assert 0.85 * len(sent) < len(got) < len(sent)
    # The faults really happened, and were caught.
    assert into_robot.dropped > 10 and into_robot.duplicated > 10 and into_robot.corrupted >= 3
    assert into_robot.delayed >= 3 and out_of_robot.corrupted + out_of_robot.dropped > 0
    assert emulator.firmware.frames_rejected >= into_robot.corrupted
    assert any(e.kind == "ignored" for e in events)  # duplicates and late frames ignored
    assert not any(e.kind == "watchdog" for e in events)
    assert final_status is not None and final_status.active and not link.link_lost()


def test_a_symlinked_port_opens_like_a_device_and_is_removed_afterwards(tmp_path):
    link_path = tmp_path / "ttyALLIBOT"
    with SerialEmulator(baud=BAUD, link_path=link_path) as emulator:
        assert emulator.path == str(link_path) and link_path.is_symlink()
        with SerialLink(str(link_path), baud=BAUD) as link:
            assert link.hello(timeout_s=1.0).robot_name == "Alli-bot"
    assert not link_path.exists() and not link_path.is_symlink()


def test_a_path_that_is_taken_is_refused(tmp_path):
    taken = tmp_path / "taken"
    taken.write_text("not a tty")
    with pytest.raises(UsageError, match="exists and is not a symlink"):
        SerialEmulator(link_path=taken)


def test_a_port_that_does_not_exist_is_a_usage_error(tmp_path):
    missing = str(tmp_path / "ttyNOPE")
    with pytest.raises(UsageError, match=r"--serial .*ttyNOPE: cannot open the serial port"):
        SerialLink(missing).open()


def test_hello_gives_up_when_nothing_answers():
    emulator = SerialEmulator(baud=BAUD)  # a pty with nobody serving it
    try:
        with SerialLink(emulator.path, baud=BAUD) as link:
            t0 = time.monotonic()
            with pytest.raises(LinkError, match="no answer from the robot"):
                link.hello(timeout_s=0.3)
            assert time.monotonic() - t0 < 0.6
    finally:
        emulator.close()


def test_a_vanished_port_is_a_lost_link_and_stop_says_it_could_not_be_sent():
    emulator = SerialEmulator(baud=BAUD).start()
    with SerialLink(emulator.path, baud=BAUD) as link:
        link.hello(timeout_s=1.0)
        emulator.close()  # the USB radio is unplugged
        assert wait_until(link.link_lost, timeout_s=0.5)
        with pytest.raises(LinkError, match=r"writing to .* failed"):
            link.send_stop()


def test_a_restarted_host_takes_over_once_the_robots_watchdog_has_tripped():
    with SerialEmulator(baud=BAUD) as emulator:
        with SerialLink(emulator.path, baud=BAUD, first_seq=30000) as first:
            first.hello(timeout_s=1.0)
            first.send_joint_targets(pose(5))
            assert wait_until(lambda: emulator.firmware.mode == "active")
        # The first host died without a STOP. The new one counts from 0, which the robot
        # judges stale against 30001, so its HELLO is ignored until the watchdog trips.
        with SerialLink(emulator.path, baud=BAUD, first_seq=0) as second:
            t0 = time.monotonic()
            second.hello(timeout_s=2.0)
            took = time.monotonic() - t0
            second.send_joint_targets(pose(9))
            assert wait_until(lambda: emulator.firmware.servo_targets_cdeg[0] == -1050)
    assert 0.3 < took < 0.9
    kinds = [e.kind for e in emulator.events()]
    assert "ignored" in kinds and kinds.index("watchdog") < len(kinds) - kinds[::-1].index("hello")


def test_a_robot_with_another_joint_order_is_refused():
    names = ("neck", "torso", "tail_1", "tail_2", *ALLI_BOT.names[4:])
    with (
        SerialEmulator(baud=BAUD, joint_map=JointMap(names=names)) as emulator,
        SerialLink(emulator.path, baud=BAUD) as link,
        pytest.raises(LinkError, match="reports joint order neck, torso, tail_1, tail_2"),
    ):
        link.hello(timeout_s=1.0)
