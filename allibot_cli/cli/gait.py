"""`allibot gait`: evaluate the gait of a terrain and print, export or plot its joint paths."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from allibot_cli.cli.options import SetOption, TerrainOption, parse_assignments
from allibot_cli.config import load_terrain
from allibot_cli.core.gait import joint_angles
from allibot_cli.core.params import PARAMS, GaitParams
from allibot_cli.errors import UsageError
from allibot_cli.robot import JOINT_NAMES


def gait(
    terrain: TerrainOption = "flat-high-friction",
    set_: SetOption = None,
    duration: Annotated[
        float | None, typer.Option(help="Seconds to sample [default: two periods].")
    ] = None,
    rate: Annotated[float, typer.Option(help="Samples per second.")] = 100.0,
    csv_path: Annotated[
        Path | None, typer.Option("--csv", help="Write time and the 12 joint angles (deg).")
    ] = None,
    plot: Annotated[
        Path | None, typer.Option(help="Write hip, knee and body angles over time as a PNG.")
    ] = None,
) -> None:
    """Evaluate the cycloidal trot and body wave for a terrain's gait parameters."""
    cfg = load_terrain(terrain)
    point = cfg.gait_point(parse_assignments(set_))
    params = GaitParams.from_symbols(point)
    if rate <= 0:
        raise UsageError(f"--rate {rate:g}: must be a positive number of samples per second")
    span = 2.0 * params.period_s if duration is None else duration
    if span <= 0:
        raise UsageError(f"--duration {span:g}: must be positive (seconds)")
    n = round(span * rate) + 1
    t = np.arange(n) / rate
    angles_deg = np.degrees(joint_angles(t, params))

    typer.echo(
        f"terrain {cfg.name}: " + ", ".join(f"{s}={point[s]:g} {PARAMS[s].unit}" for s in point)
    )
    typer.echo(f"{'joint':<8} {'min (deg)':>10} {'max (deg)':>10}")
    for j, name in enumerate(JOINT_NAMES):
        typer.echo(f"{name:<8} {angles_deg[:, j].min():>10.1f} {angles_deg[:, j].max():>10.1f}")

    if csv_path is not None:
        with open(csv_path, "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(["t_s", *(f"{name}_deg" for name in JOINT_NAMES)])
            for k in range(n):
                w.writerow([f"{t[k]:.6f}", *(f"{a:.6f}" for a in angles_deg[k])])
        typer.echo(f"wrote {n} samples to {csv_path}")
    if plot is not None:
        from allibot_cli.figures.gait import plot_joint_angles

        title = f"{cfg.name}: " + ", ".join(f"{s}={point[s]:g}" for s in ("A_H", "A_K", "A_B", "T"))
        plot_joint_angles(t, angles_deg, title, plot)
        typer.echo(f"wrote plot to {plot}")
