"""`allibot run`: run one gait on one terrain K times and report the speed of each repeat."""

from __future__ import annotations

import json
import sys
import time
from typing import Annotated

import typer

from allibot_cli.cli.db import DbOption
from allibot_cli.cli.hw_options import (
    BaudOption,
    CalibrationOption,
    CommandRateOption,
    OperatorOption,
    SerialOption,
    SourceOption,
)
from allibot_cli.cli.options import SetOption, TerrainOption, parse_assignments
from allibot_cli.errors import Interrupted, UsageError


def _backend_options(items: list[str] | None) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise UsageError(f"--option {item!r}: expected KEY=VALUE, for example urdf=robot.urdf")
        out[key.strip()] = value.strip()
    return out


class _Progress:
    """One self-rewriting line on standard error while a repeat runs (only on a terminal)."""

    def __init__(self, total: int, distance_m: float, enabled: bool):
        self.total, self.distance, self.enabled = total, distance_m, enabled
        self._last = 0.0

    def tick(self, index: int, t: float, left: float) -> None:
        now = time.monotonic()
        if not self.enabled or now - self._last < 0.2:
            return
        self._last = now
        done = min(max(1.0 - left / max(self.distance, 1e-9), 0.0), 1.0)
        bar = "#" * round(20 * done)
        sys.stderr.write(
            f"\rrepeat {index + 1}/{self.total} [{bar:<20}] t={t:6.1f} s, {left:5.2f} m to go"
        )
        sys.stderr.flush()

    def clear(self) -> None:
        if self.enabled:
            sys.stderr.write("\r" + " " * 70 + "\r")
            sys.stderr.flush()


def run(
    terrain: TerrainOption = "flat-high-friction",
    set_: SetOption = None,
    backend: Annotated[
        str, typer.Option("--backend", "-b", help="The plant: sim, or an installed backend.")
    ] = "sim",
    repeats: Annotated[
        int | None,
        typer.Option(help="Repeats of the point; by default the terrain's evaluation.repeats."),
    ] = None,
    seed: Annotated[
        int, typer.Option(help="Base seed; repeat k runs on a seed derived from it.")
    ] = 0,
    option: Annotated[
        list[str] | None,
        typer.Option(
            "--option",
            "-o",
            help="A backend option KEY=VALUE, e.g. urdf=PATH and joint_map=PATH for your own "
            "robot in the simulator. Repeat for several.",
        ),
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    serial: SerialOption = None,
    baud: BaudOption = None,
    source: SourceOption = None,
    operator: OperatorOption = None,
    calibration: CalibrationOption = None,
    command_rate_hz: CommandRateOption = None,
    db: DbOption = None,
) -> None:
    """Run a gait in simulation (or on the robot) and print each repeat and the mean speed."""
    from allibot_cli.cli.hw_options import hw_backend_options
    from allibot_cli.config import load_terrain
    from allibot_cli.services.run_point import run_point
    from allibot_cli.store import storage_url

    overrides = parse_assignments(set_)
    cfg = load_terrain(terrain)
    backend_options = {
        **_backend_options(option),
        **hw_backend_options(
            backend,
            storage_url(db, None),
            serial=serial,
            baud=baud,
            source=source,
            operator=operator,
            calibration=calibration,
            command_rate_hz=command_rate_hz,
        ),
    }
    total = repeats if repeats is not None else cfg.evaluation.repeats
    progress = _Progress(total, cfg.course.distance_m, enabled=sys.stderr.isatty())

    def report(index: int, r) -> None:
        progress.clear()
        if not json_out:
            flag = "  (speed from progress)" if r.outcome in ("timeout", "lost_tracking") else ""
            typer.echo(
                f"repeat {index + 1}  seed {r.seed:>10}  {r.outcome:<8} "
                f"time {r.travel_time_s:6.2f} s  progress {r.progress_m:5.2f} m  "
                f"speed {r.speed_cm_s:6.2f} cm/s{flag}"
            )

    result = run_point(
        backend,
        terrain,
        overrides,
        repeats=repeats,
        seed=seed,
        backend_options=backend_options,
        on_repeat=report,
        on_tick=progress.tick,
    )
    progress.clear()
    if json_out:
        typer.echo(json.dumps(result.to_json()))
    else:
        if result.interrupted and result.repeats and result.repeats[-1].outcome == "aborted":
            typer.echo(f"repeat {len(result.repeats)}  aborted by the user")
        units = {"T": "s", "N_dphi": "cycles"}
        point = ", ".join(f"{s}={v:g} {units.get(s, 'deg')}" for s, v in result.point.items())
        typer.echo(f"{result.terrain} on {result.backend}: {point}")
        typer.echo(
            f"mean speed {result.mean_speed_cm_s:.2f} ± {result.sd_speed_cm_s:.2f} cm/s over "
            f"{sum(r.outcome != 'aborted' for r in result.repeats)} repeat(s)"
        )
    if result.interrupted:
        raise Interrupted(
            f"interrupted after {len(result.repeats)} repeat(s); the robot was stopped"
        )
