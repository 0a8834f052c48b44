"""`allibot emulate`: a virtual Alli-bot on a pty and a virtual overhead camera over HTTP.

`allibot emulate-reset`: put the emulated robot back at the start (for --operator command:).
"""

from __future__ import annotations

import signal
from pathlib import Path
from typing import Annotated

import typer

from allibot_cli.cli.options import TerrainOption
from allibot_cli.errors import UsageError

# Firmware events worth a line on the terminal; every accepted JOINT_TARGETS is not.
_QUIET_KINDS = ("targets",)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise UsageError(f"--camera-size {text!r}: expected WIDTHxHEIGHT, e.g. 640x480") from None
    if not (160 <= w <= 4096 and 120 <= h <= 4096):
        raise UsageError(f"--camera-size {text}: allowed 160x120 to 4096x4096")
    return w, h


def emulate(
    terrain: TerrainOption = "flat-high-friction",
    serial: Annotated[
        Path | None, typer.Option(help="Also make the pty reachable at this path (a symlink).")
    ] = None,
    baud: Annotated[int, typer.Option(help="Baud the emulated radio paces bytes to.")] = 57600,
    camera_port: Annotated[
        int, typer.Option(help="HTTP port of the camera and control API (0: any free one).")
    ] = 0,
    camera_size: Annotated[str, typer.Option(help="Camera frames, WIDTHxHEIGHT.")] = "640x480",
    fps: Annotated[float, typer.Option(help="Camera frame rate.")] = 30.0,
    faults: Annotated[
        str | None,
        typer.Option(
            help="Faults to inject, e.g. drop=0.05,dup=0.05,corrupt=0.01,delay=0.02,"
            "camera_dropout=0.005 (probabilities per frame)."
        ),
    ] = None,
    board: Annotated[
        bool, typer.Option(help="Start by showing the chessboard tour (for allibot calibrate).")
    ] = False,
    seed: Annotated[int, typer.Option(help="Seed of the faults, noise and start poses.")] = 0,
) -> None:
    """Run a virtual Alli-bot until interrupted: the robot's firmware on a pseudo-terminal
    driving the simulated robot in real time, seen by a virtual overhead camera."""
    from allibot_cli.config.loading import load_terrain
    from allibot_cli.emulator.camera_view import BOARD_GRID, BOARD_SQUARE_M, CameraView
    from allibot_cli.emulator.control_server import EmulatorServer
    from allibot_cli.emulator.faults import FaultSpec
    from allibot_cli.emulator.virtual_robot import VirtualAlliBot

    if baud <= 0:
        raise UsageError(f"--baud {baud}: must be a positive whole number, e.g. 57600")
    if not 0 <= camera_port <= 65535:
        raise UsageError(f"--camera-port {camera_port}: allowed 0 (any free port) to 65535")
    if not 1.0 <= fps <= 120.0:
        raise UsageError(f"--fps {fps:g}: allowed 1 to 120")
    width, height = _size(camera_size)
    spec = FaultSpec.parse(faults)
    course = load_terrain(terrain)

    def show(event) -> None:
        if event.kind not in _QUIET_KINDS or event.detail == "following":
            typer.echo(f"robot: {event}")

    robot = VirtualAlliBot(
        course, baud=baud, faults=spec, seed=seed, link_path=serial, on_event=show
    )
    server = None
    try:
        view = CameraView(robot, width=width, height=height, seed=seed, board=board)
        try:
            server = EmulatorServer(robot, view, port=camera_port, fps=fps)
        except OSError as exc:
            raise UsageError(
                f"--camera-port {camera_port}: cannot listen on 127.0.0.1 ({exc.strerror})"
            ) from None
        robot.start()
        server.start()
        h_mm = robot.marker_height_m * 1000
        cols, rows = BOARD_GRID
        typer.echo(f"virtual Alli-bot on terrain {course.name!r}, {baud} baud, faults {spec}")
        typer.echo(f"serial: {robot.path}")
        typer.echo(f"camera: {server.url}")
        typer.echo(f"control: {server.base_url} (POST /reset, /board/on, /board/off, ...)")
        typer.echo(f"reset: allibot emulate-reset --port {server.port}")
        typer.echo(
            f"calibrate: board {cols}x{rows} inner corners, {BOARD_SQUARE_M * 1000:g} mm "
            f"squares (POST /board/on); markers {h_mm:g} mm above the floor "
            f"(--marker-height-mm {h_mm:g})"
        )
        typer.echo("running; Ctrl-C to stop", err=True)
        _wait_for_interrupt()
    finally:
        if server is not None:
            server.stop()
        robot.close()
    typer.echo("emulator stopped; pty and port released", err=True)


def _wait_for_interrupt() -> None:
    import threading

    stop = threading.Event()
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

    def on_signal(signum, frame) -> None:
        stop.set()

    for s in previous:
        signal.signal(s, on_signal)
    try:
        while not stop.wait(0.5):
            pass
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def emulate_reset(
    port: Annotated[int, typer.Option(help="The emulator's camera port (`allibot emulate`).")],
    host: Annotated[str, typer.Option(help="Where the emulator runs.")] = "127.0.0.1",
) -> None:
    """Put the emulated robot back at the course start (use with --operator command:)."""
    import json
    import urllib.error
    import urllib.request

    url = f"http://{host}:{port}/reset"
    try:
        with urllib.request.urlopen(urllib.request.Request(url, method="POST"), timeout=10) as r:
            answer = json.load(r)
    except (urllib.error.URLError, OSError) as exc:
        raise UsageError(f"--port {port}: no allibot emulator answers at {url} ({exc})") from None
    typer.echo(f"robot reset to the start (reset {answer.get('resets')})")
