"""Serial link latency and command rate through the firmware emulator on a real pty, and the
whole hardware loop through the virtual Alli-bot.

``link``: streams JOINT_TARGETS from the host's SerialLink at a fixed rate (absolute
deadlines, as a control loop would) and measures, per frame, the time from the host's write
call to the robot firmware accepting it (the emulator paces bytes to the baud, so this
includes the frame's time on the wire), and the command rate achieved at both ends.

``camera_to_command``: starts ``allibot emulate`` (its own process, as a robot is), runs
repeats of the hw plant's episode on it, and measures the time from a camera frame's capture
(the emulator's render time of the frame with that number on the stream) to the command it
caused being written to the serial device, and the command rate achieved.
Targets: median under 20 ms, the configured rate held within 2%. Prints JSON.

    .venv/bin/python benchmarks/link_latency.py --baud 57600 --rate-hz 50 --seconds 10
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from allibot_cli.emulator.faults import FaultSpec
from allibot_cli.emulator.serial_emulator import SerialEmulator
from allibot_cli.link.protocol import JOINT_TARGETS_FRAME_LEN
from allibot_cli.link.serial_link import SerialLink, check_command_rate


def percentile(values: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q)) if values else float("nan")


def run(baud: int, rate_hz: float, seconds: float, faults: str, seed: int) -> dict:
    check_command_rate(baud, rate_hz)
    spec = FaultSpec.parse(faults)
    with (
        SerialEmulator(baud=baud, faults=spec, seed=seed) as emulator,
        SerialLink(emulator.path, baud=baud) as link,
    ):
        link.hello()
        n = round(seconds * rate_hz)
        start = time.monotonic() + 0.05
        for k in range(n):
            deadline = start + k / rate_hz
            delay = deadline - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            phase = 2 * np.pi * k / rate_hz
            link.send_joint_targets(np.radians(20.0 * np.sin(phase + np.arange(12))))
        time.sleep(0.2 + spec.delay_ms / 1000.0 * (spec.delay > 0))
        link.send_stop()
        time.sleep(0.05)
        events = [e for e in emulator.events() if e.kind == "targets"]
        boot_s = emulator.boot_s
        sent = {m.seq: t for t, m in link.sent if m.TYPE.name == "JOINT_TARGETS"}

    latencies_ms = [1000 * (boot_s + e.time_s - sent[e.seq]) for e in events if e.seq in sent]
    send_times = sorted(sent.values())
    receive_times = [boot_s + e.time_s for e in events]
    send_rate = (len(send_times) - 1) / (send_times[-1] - send_times[0])
    receive_rate = (
        (len(receive_times) - 1) / (receive_times[-1] - receive_times[0])
        if len(receive_times) > 1
        else float("nan")
    )
    return {
        "baud": baud,
        "configured_rate_hz": rate_hz,
        "seconds": seconds,
        "faults": str(spec),
        "frame_bytes": JOINT_TARGETS_FRAME_LEN,
        "wire_time_ms": 1000 * JOINT_TARGETS_FRAME_LEN * 10 / baud,
        "frames_sent": len(sent),
        "frames_accepted_by_robot": len(events),
        "achieved_send_rate_hz": round(send_rate, 3),
        "achieved_receive_rate_hz": round(receive_rate, 3),
        "send_rate_error_pct": round(100 * (send_rate - rate_hz) / rate_hz, 3),
        "write_to_robot_latency_ms": {
            "median": round(statistics.median(latencies_ms), 3),
            "p99": round(percentile(latencies_ms, 99), 3),
            "max": round(max(latencies_ms), 3),
        },
    }


def camera_to_command(repeats: int, seed: int) -> dict:
    """Frame capture -> command written, through `allibot emulate` in its own process."""
    import subprocess
    import sys
    import tempfile
    import urllib.request
    from pathlib import Path

    import yaml

    from allibot_cli.backends.hw import HwBackend
    from allibot_cli.config.loading import load_terrain, terrain_text
    from allibot_cli.core.episode import run_episode
    from allibot_cli.core.params import GaitParams
    from allibot_cli.vision.calibration import FloorCalibration

    with tempfile.TemporaryDirectory() as tmp:
        data = yaml.safe_load(terrain_text("flat-high-friction"))
        data["name"] = "latency"
        # 8 s episodes towards a goal 1 m away: they end by timeout, which is all the timing needs.
        data["course"].update(goal_xy_m=[1.0, 0.0], timeout_s=8.0)
        course_path = Path(tmp) / "latency.yaml"
        course_path.write_text(yaml.safe_dump(data), encoding="utf-8")
        allibot = str(Path(sys.executable).with_name("allibot"))
        emu = subprocess.Popen(
            [allibot, "emulate", "--terrain", str(course_path)],
            stdout=subprocess.PIPE,
            text=True,
        )
        try:
            info = {}
            while not {"serial", "camera", "control"} <= set(info):
                key, _, value = emu.stdout.readline().partition(": ")
                info[key] = value.strip().split(" ")[0]
            base = info["control"]
            status = json.load(urllib.request.urlopen(base + "/status"))
            terrain = load_terrain(str(course_path))
            cal = _virtual_camera_calibration(status["marker_height_m"])
            reset = (
                f'{sys.executable} -c "import urllib.request as u; '
                f"u.urlopen(u.Request('{base}/reset', method='POST'))\""
            )
            plant = HwBackend().create_plant(
                terrain,
                serial=info["serial"],
                source=info["camera"],
                operator=f"command:{reset}",
                calibration=FloorCalibration.model_validate(cal),
            )
            gait = GaitParams.from_symbols({"A_K": 25, "A_B": 20, "T": 2, "A_H": 30, "N_dphi": 1})
            latencies, rates, outcomes = [], [], []
            try:
                for k in range(repeats):
                    result = run_episode(plant, terrain, gait, seed + k)
                    outcomes.append(result.outcome)
                    rec = result.recording
                    t0 = rec["t0_monotonic_s"]
                    truth = json.load(urllib.request.urlopen(f"{base}/truth?since={t0 - 1}"))
                    # The stream's frames by their number on the plant's connection.
                    connection = truth["frames"][-1][6]
                    capture_s = {
                        int(row[7]): row[1] for row in truth["frames"] if row[6] == connection
                    }
                    numbers = dict(zip(rec["frames"]["t_s"], rec["frames"]["number"], strict=True))
                    cmds = rec["commands"]
                    for t_cmd, t_frame in zip(cmds["t_s"], cmds["frame_t_s"], strict=True):
                        number = numbers.get(t_frame)
                        if number in capture_s:
                            latencies.append(1000 * (t0 + t_cmd - capture_s[number]))
                    t = cmds["t_s"]
                    rates.append((len(t) - 1) / (t[-1] - t[0]))
            finally:
                plant.close()
            physics = json.load(urllib.request.urlopen(base + "/status"))["physics"]
        finally:
            emu.terminate()
            emu.wait(timeout=20)
    rate_hz = terrain.evaluation.control_rate_hz
    achieved = statistics.mean(rates)
    return {
        "repeats": repeats,
        "outcomes": outcomes,
        "commands_matched_to_frames": len(latencies),
        "capture_to_command_written_ms": {
            "median": round(statistics.median(latencies), 3),
            "p99": round(percentile(latencies, 99), 3),
            "max": round(max(latencies), 3),
        },
        "configured_command_rate_hz": rate_hz,
        "achieved_command_rate_hz": round(achieved, 3),
        "command_rate_error_pct": round(100 * (achieved - rate_hz) / rate_hz, 3),
        "emulator_physics": physics,
        "targets": {"median_ms": 20.0, "rate_error_pct": 2.0},
    }


def _virtual_camera_calibration(marker_height_m: float) -> dict:
    """The emulator camera's own model, as a calibration (the benchmark times, not fits)."""
    from allibot_cli.vision.virtual_camera import overhead_camera

    c = overhead_camera(640, 480)
    return {
        "id": None,
        "method": "points",
        "image_width_px": 640,
        "image_height_px": 480,
        "camera_matrix": c.camera_matrix.tolist(),
        "dist_coeffs": c.dist_coeffs.tolist(),
        "rvec": c.rvec.tolist(),
        "tvec": c.tvec.tolist(),
        "marker_height_m": marker_height_m,
        "parallax_corrected": True,
        "rms_px": 0.0,
        "fit_rms_px": 0.0,
        "floor_error_mean_mm": 0.0,
        "floor_error_max_mm": 0.0,
        "views": 0,
        "points": 0,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baud", type=int, default=57600)
    parser.add_argument("--rate-hz", type=float, default=50.0)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--faults", default="none")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=2, help="hw episodes through the emulator")
    args = parser.parse_args()
    result = {
        "link": run(args.baud, args.rate_hz, args.seconds, args.faults, args.seed),
        "camera_to_command": camera_to_command(args.repeats, args.seed),
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
