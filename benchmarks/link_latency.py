"""Serial link latency and command rate through the firmware emulator on a real pty.

Streams JOINT_TARGETS from the host's SerialLink at a fixed rate (absolute deadlines, as a
control loop would) and measures, per frame, the time from the host's write call to the
robot firmware accepting it (the emulator paces bytes to the baud, so this includes the
frame's time on the wire), and the command rate achieved at both ends. Prints JSON.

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baud", type=int, default=57600)
    parser.add_argument("--rate-hz", type=float, default=50.0)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--faults", default="none")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(json.dumps(run(args.baud, args.rate_hz, args.seconds, args.faults, args.seed), indent=2))


if __name__ == "__main__":
    main()
