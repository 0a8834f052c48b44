"""Paths on the floor: start, goal, acceptance circle, the path and the heading over time."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from allibot_cli.figures._style import pyplot, save


@dataclass(frozen=True)
class FloorPath:
    label: str
    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    heading_rad: np.ndarray
    colour: str | None = None  # None: the next colour of the cycle
    linestyle: str = "-"


def draw_heading_arrows(ax, path, colour: str, scale: float, every_s: float = 2.0) -> None:
    """Arrows along ``path`` (anything with t_s, x_m, y_m, heading_rad) every ``every_s``."""
    marks = np.searchsorted(path.t_s, np.arange(0.0, path.t_s[-1] + 1e-9, every_s))
    marks = marks[marks < len(path.t_s)]
    ax.quiver(
        path.x_m[marks],
        path.y_m[marks],
        np.cos(path.heading_rad[marks]),
        np.sin(path.heading_rad[marks]),
        color=colour,
        angles="xy",
        scale_units="xy",
        scale=scale,
        width=0.004,
    )


def plot_paths(
    paths: Sequence[FloorPath],
    start_xy: Sequence[float],
    goal_xy: Sequence[float],
    radius_m: float,
    title: str,
    path: Path | str,
    heading_every_s: float = 2.0,
) -> Path:
    """Top view of one or more runs; arrows show the heading every ``heading_every_s``."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 5.5))
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.1, top=0.88)
    circle = plt.Circle(goal_xy, radius_m, color="tab:green", alpha=0.15, label="acceptance")
    ax.add_patch(circle)
    ax.plot(*start_xy, marker="o", color="black", markersize=8, linestyle="", label="start")
    ax.plot(*goal_xy, marker="*", color="tab:green", markersize=14, linestyle="", label="goal")
    colours = ("tab:blue", "tab:orange", "tab:purple", "tab:red", "tab:brown")
    # Heading arrows a twelfth of the course long, whatever its length.
    course_m = max(float(np.hypot(goal_xy[0] - start_xy[0], goal_xy[1] - start_xy[1])), 0.05)
    arrow_scale = 12.0 / course_m
    for k, fp in enumerate(paths):
        colour = fp.colour or colours[k % len(colours)]
        ax.plot(fp.x_m, fp.y_m, color=colour, linewidth=2, linestyle=fp.linestyle, label=fp.label)
        if len(fp.t_s):
            draw_heading_arrows(ax, fp, colour, arrow_scale, heading_every_s)
            finite = np.flatnonzero(np.isfinite(fp.x_m) & np.isfinite(fp.y_m))
            if len(finite):
                end = finite[-1]
                ax.plot(fp.x_m[end], fp.y_m[end], marker="X", color=colour, markersize=8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x along the course (m)")
    ax.set_ylabel("y, left (m)")
    ax.set_title(f"{title}: floor paths\n(arrows: heading every {heading_every_s:g} s; X: end)")
    ax.legend(loc="best", fontsize=8)
    path = Path(path)
    save(fig, path)
    return path
