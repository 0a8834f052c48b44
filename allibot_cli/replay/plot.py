"""The replay figure: the run on the floor and its guidance signals over time.

Left, the floor: start, goal, acceptance circle and the stored path (with the simulated one
when there is one). Right, over time, one panel each: heading, line-of-sight error angle, and
the steering offsets gamma_B (body) and gamma_L (legs); stored solid, simulated dashed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from allibot_cli.figures.trajectory import draw_heading_arrows


def plot_replay(record: Any, stored: Any, simulated: Any | None, terrain: Any, path: Path) -> Path:
    from allibot_cli.figures._style import pyplot, save

    plt = pyplot()
    fig = plt.figure(figsize=(13, 7.5), constrained_layout=True)
    grid = fig.add_gridspec(4, 2, width_ratios=(1.15, 1.0))
    floor = fig.add_subplot(grid[:, 0])
    heading_ax = fig.add_subplot(grid[0, 1])
    error_ax = fig.add_subplot(grid[1, 1], sharex=heading_ax)
    body_ax = fig.add_subplot(grid[2, 1], sharex=heading_ax)
    legs_ax = fig.add_subplot(grid[3, 1], sharex=heading_ax)

    is_sim = record.backend == "sim"
    stored_label = f"stored ({record.backend})"
    sim_label = "replayed (sim)" if is_sim else "simulated (sim, same seed)"
    runs = [(stored.trajectory, stored_label, "tab:blue", "-")]
    if simulated is not None:
        runs.append((simulated.trajectory, sim_label, "tab:orange", "--"))

    course = terrain.course
    floor.add_patch(
        plt.Circle(
            course.goal_xy_m,
            course.acceptance_radius_m,
            color="tab:green",
            alpha=0.15,
            label="acceptance circle",
        )
    )
    floor.plot(*course.start_xy_m, "ko", markersize=7, label="start")
    floor.plot(*course.goal_xy_m, "*", color="tab:green", markersize=14, label="goal")
    arrow_scale = 12.0 / max(course.distance_m, 0.05)
    for tr, label, colour, style in runs:
        floor.plot(tr.x_m, tr.y_m, color=colour, linestyle=style, linewidth=2, label=label)
        if len(tr.t_s):
            draw_heading_arrows(floor, tr, colour, arrow_scale)
    floor.set_aspect("equal", adjustable="datalim")
    floor.set_xlabel("x along the course (m)")
    floor.set_ylabel("y, left (m)")
    floor.set_title("floor path (arrows: heading every 2 s)")
    floor.legend(loc="best", fontsize=8)

    # One signal per panel, the same colour per run in every panel (legend in the first).
    panels = (
        (heading_ax, "heading_rad", "heading (deg)"),
        (error_ax, "error_rad", "error angle e (deg)"),
        (body_ax, "gamma_b_rad", "γ_B, body (deg)"),
        (legs_ax, "gamma_l_rad", "γ_L, legs (deg)"),
    )
    for ax, key, ylabel in panels:
        for tr, label, colour, style in runs:
            ax.plot(
                tr.t_s, np.degrees(getattr(tr, key)), color=colour, linestyle=style, label=label
            )
        ax.set_ylabel(ylabel)
        if ax is not legs_ax:
            ax.tick_params(labelbottom=False)
    legs_ax.set_xlabel("time (s)")
    heading_ax.legend(loc="best", fontsize=7)

    speed = "-" if record.speed_cm_s is None else f"{record.speed_cm_s:.2f} cm/s"
    where = (
        f"{record.study_name} trial {record.trial_number} repeat {record.repeat_index}"
        if record.study_name
        else record.kind
    )
    extra = ""
    if simulated is not None and not is_sim:
        sim_speed = simulated.speed_cm_s
        extra = f"; simulated: {simulated.outcome}, {sim_speed:.2f} cm/s"
    fig.suptitle(
        f"run {record.id} ({where}) on {record.terrain_name}: {record.outcome}, {speed}{extra}"
    )
    path = Path(path)
    save(fig, path)
    return path
