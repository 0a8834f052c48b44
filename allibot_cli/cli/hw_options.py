"""The hardware backend's command-line options, shared by `allibot tune` (and usable by any
command that builds an ``hw`` plant): they become the picklable ``backend_options`` dict that
``HwBackend.create_plant`` takes, with ``--calibration`` resolved from the trial database."""

from __future__ import annotations

from typing import Annotated, Any

import typer

from allibot_cli.errors import UsageError

SerialOption = Annotated[
    str | None,
    typer.Option(
        "--serial",
        help="hw: the robot's serial port or pyserial URL (the XBee, or `allibot emulate`'s pty).",
    ),
]
BaudOption = Annotated[int | None, typer.Option("--baud", help="hw: line speed [default: 57600].")]
SourceOption = Annotated[
    str | None,
    typer.Option("--source", help="hw: camera device index or http/rtsp URL [default: the rig's]."),
]
OperatorOption = Annotated[
    str | None,
    typer.Option(
        "--operator",
        help="hw: who returns the robot to the start between repeats: prompt (ask on the "
        "terminal, default), auto (wait until it is there and still) or command:CMD.",
    ),
]
CalibrationOption = Annotated[
    str | None,
    typer.Option(
        "--calibration",
        help="hw: a stored calibration id or a calibration YAML file [default: the newest stored].",
    ),
]
CommandRateOption = Annotated[
    float | None,
    typer.Option(
        "--command-rate-hz", help="hw: joint-target stream rate [default: the control rate]."
    ),
]


def hw_backend_options(
    backend: str,
    url: str,
    *,
    serial: str | None = None,
    baud: int | None = None,
    source: str | None = None,
    operator: str | None = None,
    calibration: str | None = None,
    command_rate_hz: float | None = None,
) -> dict[str, Any]:
    """``backend_options`` for ``backend``; the hw flags are refused for other backends."""
    given = {
        "--serial": serial,
        "--baud": baud,
        "--source": source,
        "--operator": operator,
        "--calibration": calibration,
        "--command-rate-hz": command_rate_hz,
    }
    if backend != "hw":
        used = [flag for flag, value in given.items() if value is not None]
        if used:
            raise UsageError(f"{used[0]} applies to --backend hw only (this run uses {backend!r})")
        return {}
    if serial is None:
        raise UsageError(
            "--backend hw needs --serial PATH: the robot's radio (e.g. /dev/ttyUSB0) or the "
            "pty that `allibot emulate` prints"
        )
    from allibot_cli.backends.hw.operator import Operator

    # Refuse what can be refused before anything is written to the database.
    who = Operator.parse(operator or "prompt")
    options: dict[str, Any] = {"serial": serial, "calibration": _calibration(calibration, url)}
    who.check_usable()
    for key, value in (
        ("baud", baud),
        ("source", source),
        ("operator", operator),
        ("command_rate_hz", command_rate_hz),
    ):
        if value is not None:
            options[key] = value
    return options


def _calibration(given: str | None, url: str) -> dict[str, Any] | str:
    """The calibration as a dict (stored: newest or by id), or the YAML file's path."""
    if given is not None and not given.isdigit():
        from pathlib import Path

        from allibot_cli.vision.calibration import load_calibration_file

        load_calibration_file(Path(given))  # a bad file is refused here, before the study
        return str(Path(given).resolve())
    from allibot_cli.store import open_store
    from allibot_cli.store.calibrations import load_calibration

    with open_store(url) as store, store.session() as session:
        cal = load_calibration(session, None if given is None else int(given))
    return cal.model_dump(mode="json")
