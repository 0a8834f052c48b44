"""One real small sim study shared by the report, replay and runs tests (built once a session).

`allibot tune` on a 0.4 m course with 8 s episodes: budget 4 with the terrain's hand-tuned
baseline queued first, 2 seed points, 2 repeats per point; and a second study of 3 evaluations
with 1 repeat and no hand-tuned point.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

from allibot_cli.config.loading import terrain_text
from tests.conftest import run_allibot

STUDY = "report-course-sim"
BUDGET, SEED_POINTS, REPEATS = 4, 2, 2
# A second study of the same course without the hand-tuned point: its baseline is the mean of
# its random seed points.
RANDOM_STUDY = "report-course-random"
RANDOM_BUDGET = 3


@dataclass(frozen=True)
class TunedStudy:
    directory: Path
    db: Path
    terrain: Path  # the terrain file the study was tuned with
    study: str = STUDY


def write_course(path: Path, name: str = "report-course", **course) -> Path:
    data = yaml.safe_load(terrain_text("flat-high-friction"))
    data["name"] = name
    data["course"].update(
        {"goal_xy_m": [0.4, 0.0], "acceptance_radius_m": 0.1, "timeout_s": 8.0, **course}
    )
    data["optimiser"].update(budget=BUDGET, seed_points=SEED_POINTS)
    data["evaluation"]["repeats"] = REPEATS
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


_BUILT: dict[str, TunedStudy] = {}


def build_study(directory: Path) -> TunedStudy:
    if "study" in _BUILT:
        return _BUILT["study"]
    directory.mkdir(parents=True, exist_ok=True)
    terrain = write_course(directory / "report-course.yaml")
    db = directory / "study.db"
    proc = run_allibot(
        "tune",
        "--terrain",
        str(terrain),
        "--db",
        str(db),
        "--enqueue",
        "baseline",
        cwd=directory,
    )
    assert proc.returncode == 0, proc.stderr
    proc = run_allibot(
        "tune", "--terrain", str(terrain), "--db", str(db), "--study", RANDOM_STUDY,
        "--budget", str(RANDOM_BUDGET), "--repeats", "1", "--seed", "5",
        cwd=directory,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    _BUILT["study"] = TunedStudy(directory, db, terrain)
    return _BUILT["study"]


@pytest.fixture(scope="session")
def tuned_study(tmp_path_factory) -> TunedStudy:
    return build_study(tmp_path_factory.mktemp("tuned-study"))
