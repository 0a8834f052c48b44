"""Joint angles over two periods, in the manner of the paper's figures 4 and 5."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from allibot_cli.figures._style import pyplot, save
from allibot_cli.robot import BODY_IDX, HIP_IDX, JOINT_NAMES, KNEE_IDX


def plot_joint_angles(
    t_s: np.ndarray, angles_deg: np.ndarray, title: str, path: Path | str
) -> Path:
    """Three stacked panels (hips, knees, body) of servo angle (deg) against time (s)."""
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    fig.subplots_adjust(left=0.1, right=0.87, bottom=0.07, top=0.9, hspace=0.1)
    groups = (("Hips", HIP_IDX), ("Knees", KNEE_IDX), ("Body (head to tail)", BODY_IDX))
    for ax, (label, idx) in zip(axes, groups, strict=True):
        # Paired joints overlap exactly (hips 1 and 2, ...): dashes keep both visible.
        for k, j in enumerate(idx):
            ax.plot(
                t_s,
                angles_deg[:, j],
                label=JOINT_NAMES[j],
                linewidth=2.2 if k % 2 == 0 else 1.6,
                linestyle="-" if k % 2 == 0 else "--",
            )
        ax.set_ylabel(f"{label}\nangle (deg)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
        ax.axhline(0.0, color="black", linewidth=0.6)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(title)
    path = Path(path)
    save(fig, path)
    return path
