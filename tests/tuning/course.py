"""A short course for tuning tests: the real simulator, episodes of a few simulated seconds."""

from __future__ import annotations

from pathlib import Path

import yaml

from allibot_cli.config.loading import terrain_text


def short_course(
    tmp_path: Path,
    name: str = "short-course",
    timeout_s: float = 2.0,
    goal_x_m: float = 0.4,
    **edits,
) -> Path:
    """A copy of flat-high-friction with a ``goal_x_m`` course and a ``timeout_s`` episode."""
    data = yaml.safe_load(terrain_text("flat-high-friction"))
    data["name"] = name
    data["course"].update(goal_xy_m=[goal_x_m, 0.0], acceptance_radius_m=0.1, timeout_s=timeout_s)
    data["optimiser"].update(budget=6, seed_points=3)
    data["evaluation"]["repeats"] = 1
    for key, value in edits.items():
        section, _, field = key.partition("__")
        data[section][field] = value
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path
