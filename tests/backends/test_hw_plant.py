"""The hw plant against the virtual Alli-bot: real bytes over a real pty, real frames over real
HTTP, the PyBullet robot walking in real time. One emulator serves the whole module."""

from __future__ import annotations

import sys
import time

import numpy as np
import pytest

from allibot_cli.backends import load_backend
from allibot_cli.core.episode import run_episode
from allibot_cli.core.params import GaitParams
from tests.emulator.rig import (
    FAST_GAIT,
    InProcessEmulator,
    course_config,
    marker_errors_m,
    post,
    short_course,
    wait_until,
)

pytestmark = pytest.mark.slow

GAIT = GaitParams.from_symbols({**FAST_GAIT, "A_H": 30.0, "N_dphi": 1.0})


def reset_one_liner(base_url: str) -> str:
    return (
        f'{sys.executable} -c "import urllib.request as u; '
        f"u.urlopen(u.Request('{base_url}/reset', method='POST'))\""
    )


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    return course_config(short_course(tmp_path_factory.mktemp("hw")))


@pytest.fixture(scope="module")
def emulator(course):
    emu = InProcessEmulator(course)
    yield emu
    emu.close()


def make_plant(emu, terrain, **options):
    opts = {
        "serial": emu.robot.path,
        "source": emu.server.url,
        "operator": "command:" + reset_one_liner(emu.base_url),
        "calibration": emu.calibration.model_dump(mode="json"),
        **options,
    }
    return load_backend("hw").create_plant(terrain, **opts)


@pytest.fixture
def plant(emulator, course):
    # One host at a time on the robot's port, as on a real serial line: two readers of one
    # pty would each get part of the robot's frames.
    p = make_plant(emulator, course)
    yield p
    p.close()


def robot_stopped_after(emu, t: float) -> bool:
    """The robot's log shows it went to the safe pose (STOP or watchdog) after ``t``."""
    events = emu.robot.events()
    boot = emu.robot.serial.boot_s
    return any(e.kind in ("stop", "watchdog") and boot + e.time_s >= t for e in events) and (
        emu.robot.mode in ("stopped", "watchdog")
    )


def test_a_repeat_reaches_the_goal_as_the_robot_itself_measured_it(emulator, plant, course):
    result = run_episode(plant, course, GAIT, seed=1)
    # On a machine too busy for real time, say how busy (physics time dropped, frames used).
    why = (result.message, emulator.robot.stats, len(result.recording["frames"]["t_s"]))
    assert result.outcome == "reached", why
    rec = result.recording
    t0 = rec["t0_monotonic_s"]
    walk = next(w for w in emulator.robot.walks() if t0 <= w.start_s <= t0 + 0.5)
    assert walk.ended_by != "watchdog", "the host stalled for 0.5 s: is the machine overloaded?"
    assert walk.ended_by == "stop" and walk.speed_cm_s is not None
    assert result.speed_cm_s == pytest.approx(walk.speed_cm_s, rel=0.05)

    # Every marker position the host measured is within 1 cm of where the robot really was.
    errors = marker_errors_m(rec, emulator.view.truth(rec["t0_monotonic_s"] - 1.0))
    assert len(errors) > 0.9 * len(rec["frames"]["t_s"])
    assert errors.max() < 0.01, errors.max()

    # The recording: frame times, the commands with increasing sequence numbers, calibration.
    assert rec["backend"] == "hw" and rec["calibration_id"] == 1
    cmds = rec["commands"]
    assert len(cmds["t_s"]) >= 0.9 * len(rec["frames"]["t_s"])
    assert np.all(np.diff(cmds["seq"]) > 0)
    assert len(rec["stops"]["seq"]) == 3
    # What the robot followed is what was sent: same numbers, same targets.
    sent = dict(zip(cmds["seq"], map(tuple, cmds["targets_cdeg"]), strict=True))
    followed = [e for e in emulator.robot.events() if e.kind == "targets" and e.seq in sent]
    assert len(followed) == len(sent)
    assert all(e.targets_cdeg == sent[e.seq] for e in followed)
    assert robot_stopped_after(emulator, rec["t0_monotonic_s"])


def test_out_of_limit_targets_are_clamped_before_they_are_sent(emulator, plant, course):
    post(emulator.base_url, "/reset")
    plant.reset(seed=2)
    plant.observe()
    plant.actuate(np.radians(np.full(12, 90.0)))
    plant.advance(1 / 30)
    plant.stop()
    targets = plant.recording()["commands"]["targets_cdeg"]
    assert max(targets[0]) == 4500 and targets[0][5] == 3500  # hips 45 deg, knees 35 deg
    assert wait_until(lambda: emulator.robot.mode == "stopped")


def test_serial_link_dropping_mid_repeat_stops_the_robot(emulator, plant, course):
    cut = []

    def cut_soon(t: float, left: float) -> None:
        if t > 1.0 and not cut:
            emulator.robot.serial.cut_link()
            cut.append(t)

    try:
        began = time.monotonic()
        result = run_episode(plant, course, GAIT, seed=3, on_tick=cut_soon)
        assert result.outcome == "error" and "serial link lost" in result.message
        # The watchdog put the robot in the safe pose; the host also sent its STOPs.
        assert wait_until(lambda: robot_stopped_after(emulator, began), 2.0)
        boot = emulator.robot.serial.boot_s
        kinds = [e.kind for e in emulator.robot.events() if boot + e.time_s >= began]
        assert "watchdog" in kinds
        assert len(result.recording["stops"]["seq"]) == 3
    finally:
        emulator.robot.serial.restore_link()


def test_camera_dropout_ends_the_repeat_as_lost_tracking_and_stops(emulator, plant, course):
    def unplug_soon(t: float, left: float) -> None:
        if t > 1.0:
            emulator.view.set_camera(False)

    try:
        began = time.monotonic()
        result = run_episode(plant, course, GAIT, seed=4, on_tick=unplug_soon)
        assert result.outcome == "lost_tracking", result.message
        assert wait_until(lambda: robot_stopped_after(emulator, began), 2.0)
        stops = [e for e in emulator.robot.events() if e.kind == "stop"]
        assert emulator.robot.serial.boot_s + stops[-1].time_s >= began
    finally:
        emulator.view.set_camera(True)


def test_a_repeat_past_its_timeout_stops_the_robot(emulator, course):
    quick = course.model_copy(
        update={"course": course.course.model_copy(update={"timeout_s": 1.5})}
    )
    post(emulator.base_url, "/reset")
    with _closing(make_plant(emulator, quick, operator="auto")) as p:
        began = time.monotonic()
        result = run_episode(p, quick, GAIT, seed=5)
    assert result.outcome == "timeout", result.message
    assert 1.5 <= result.travel_time_s < 1.7
    assert wait_until(lambda: robot_stopped_after(emulator, began), 2.0)


class _closing:
    def __init__(self, plant):
        self.plant = plant

    def __enter__(self):
        return self.plant

    def __exit__(self, *exc):
        self.plant.close()


def test_with_serial_faults_a_repeat_completes_and_no_corrupted_frame_is_acted_on(course):
    emu = InProcessEmulator(course, faults="drop=0.05,dup=0.05,corrupt=0.01", seed=5)
    try:
        with _closing(make_plant(emu, course)) as p:
            result = run_episode(p, course, GAIT, seed=6)
        assert result.outcome == "reached", result.message
        inbound, _ = emu.robot.serial.fault_counts()
        assert inbound.dropped > 0 and inbound.duplicated > 0
        fw = emu.robot.serial.firmware
        assert fw.frames_ignored > 0  # the duplicates
        assert fw.frames_rejected > 0  # the corrupted ones (this seed corrupts packet 14)
        # Everything the robot followed is exactly a command the host sent under that number.
        sent = {}
        for _t, msg in p.link.sent:
            if type(msg).__name__ == "JointTargets":
                sent[msg.seq] = msg.targets_cdeg
        followed = [e for e in emu.robot.events() if e.kind == "targets"]
        assert followed and all(e.targets_cdeg == sent[e.seq] for e in followed)
        assert len(followed) < len(sent)  # some were lost on the way
    finally:
        emu.close()


def test_leaving_the_arena_ends_the_repeat_and_stops_the_robot(emulator, course, tmp_path):
    from allibot_cli.vision.rig import load_rig

    rig = load_rig().model_dump(mode="json")
    rig["name"] = "narrow"
    rig["arena"] = {"x_m": [-0.5, 0.06], "y_m": [-0.75, 0.75]}
    rig_file = tmp_path / "narrow.yaml"
    import yaml

    rig_file.write_text(yaml.safe_dump(rig), encoding="utf-8")
    with _closing(make_plant(emulator, course, rig=str(rig_file))) as p:
        began = time.monotonic()
        result = run_episode(p, course, GAIT, seed=7)
    assert result.outcome == "lost_tracking" and "left the arena" in result.message
    assert wait_until(lambda: robot_stopped_after(emulator, began), 2.0)


def test_allibot_run_on_the_hw_backend_past_its_timeout(emulator, course, tmp_path, cli):
    import json

    import yaml

    data = course.model_dump(mode="json")
    data["course"]["timeout_s"] = 1.0
    terrain = tmp_path / "quick.yaml"
    terrain.write_text(yaml.safe_dump(data), encoding="utf-8")
    cal = tmp_path / "cal.yaml"
    cal.write_text(emulator.calibration.to_yaml(), encoding="utf-8")
    began = time.monotonic()
    proc = cli(
        "run",
        *("--backend", "hw", "--terrain", str(terrain), "--repeats", "1", "--json"),
        *("--serial", emulator.robot.path, "--source", emulator.server.url),
        *("--calibration", str(cal), "--operator", f"command:{reset_one_liner(emulator.base_url)}"),
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["repeats"][0]["outcome"] == "timeout", out["repeats"][0]["message"]
    assert wait_until(lambda: robot_stopped_after(emulator, began), 2.0)
