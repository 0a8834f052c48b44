"""`allibot replay` on the runs of a real small sim study, as a user runs it."""

from __future__ import annotations

import json
import shutil
import sqlite3

import numpy as np
import pytest

from tests.conftest import run_allibot
from tests.report.study_db import STUDY, tuned_study, write_course  # noqa: F401

pytestmark = pytest.mark.slow


def stored_run(db, run_id: int) -> dict:
    con = sqlite3.connect(db)
    con.row_factory = sqlite3.Row
    row = dict(con.execute("SELECT * FROM allibot_runs WHERE id = ?", (run_id,)).fetchone())
    con.close()
    return row


def test_a_stored_sim_run_is_reproduced_exactly(tuned_study, tmp_path):  # noqa: F811
    proc = run_allibot(
        "replay", "--study", STUDY, "--trial", "1", "--repeat", "1",
        "--db", str(tuned_study.db), "--json", "--plot", str(tmp_path / "replay.png"),
        cwd=tuned_study.directory,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    stored = stored_run(tuned_study.db, result["run_id"])
    assert (stored["study_name"], stored["trial_number"], stored["repeat_index"]) == (STUDY, 1, 1)
    assert result["max_deviation"] == 0.0 and result["reproduced"] is True
    assert set(result["deviation_by_field"].values()) == {0.0}
    assert result["simulated"]["outcome"] == stored["outcome"]
    assert result["simulated"]["speed_cm_s"] == stored["speed_cm_s"]
    assert result["simulated"]["samples"] == len(json.loads(stored["trajectory"])["t_s"])
    # The terrain file it was tuned with is found by name in the working directory.
    assert result["terrain"]["status"] == "unchanged"
    assert result["terrain"]["compared_with"] == "report-course.yaml"
    assert (tmp_path / "replay.png").read_bytes()[:4] == b"\x89PNG"


def test_a_changed_terrain_file_is_reported_and_the_stored_terrain_replayed(
    tuned_study,  # noqa: F811
    tmp_path,
):
    changed = write_course(tmp_path / "report-course.yaml", timeout_s=5.0)
    proc = run_allibot("replay", "1", "--db", str(tuned_study.db), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "terrain 'report-course' HAS CHANGED since this run" in proc.stdout
    assert "replayed with the terrain text stored with the run" in proc.stdout
    assert "(reproduced exactly)" in proc.stdout  # the stored 8 s course, not the 5 s one

    explicit = run_allibot(
        "replay", "1", "--db", str(tuned_study.db), "--terrain", str(changed), "--json",
        cwd=tuned_study.directory,
    )  # fmt: skip
    data = json.loads(explicit.stdout)
    assert data["terrain"]["status"] == "changed" and data["max_deviation"] == 0.0
    assert data["terrain"]["current_sha256"] != data["terrain"]["stored_sha256"]


def test_without_a_terrain_file_the_replay_says_it_could_not_compare(tuned_study, tmp_path):  # noqa: F811
    proc = run_allibot("replay", "2", "--db", str(tuned_study.db), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "no terrain file found to compare with" in proc.stdout
    assert "give --terrain FILE" in proc.stdout


def test_a_sim_run_films_the_overhead_view(tuned_study, tmp_path):  # noqa: F811
    import cv2

    con = sqlite3.connect(tuned_study.db)
    run_id, travel = con.execute(
        "SELECT id, travel_time_s FROM allibot_runs ORDER BY travel_time_s LIMIT 1"
    ).fetchone()
    con.close()
    video = tmp_path / "run.mp4"
    proc = run_allibot("replay", str(run_id), "--db", str(tuned_study.db), "--video", str(video))
    assert proc.returncode == 0, proc.stderr
    assert "(reproduced exactly)" in proc.stdout and f"wrote video to {video}" in proc.stdout
    capture = cv2.VideoCapture(str(video))
    frames = []
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        frames.append(frame)
    capture.release()
    assert abs(len(frames) - (travel * 15 + 1)) <= 2
    assert frames[0].shape == (360, 480, 3)
    # The robot moves: the first and last frames differ.
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 1.0


@pytest.fixture
def hardware_db(tuned_study, tmp_path):  # noqa: F811
    """A copy of the study database with one run recorded as the hw backend stores it.

    No robot here: the recording is a real episode of the episode loop (trajectory, error
    angle, steering offsets), made on the simulator with the terrain and seed stored beside it.
    """
    from allibot_cli.backends import load_backend
    from allibot_cli.config.loading import parse_terrain
    from allibot_cli.core.episode import run_episode
    from allibot_cli.core.params import GaitParams
    from allibot_cli.store import open_store, record_from_result, storage_url

    db = tmp_path / "hw.db"
    shutil.copy(tuned_study.db, db)
    text = tuned_study.terrain.read_text()
    terrain = parse_terrain(text, "course")
    point = terrain.gait_point(terrain.baseline)
    plant = load_backend("sim").create_plant(terrain)
    try:
        result = run_episode(plant, terrain, GaitParams.from_symbols(point), seed=1234)
    finally:
        plant.close()
    with open_store(storage_url(db)) as store, store.session() as session:
        record = record_from_result(
            result,
            repeat_index=0,
            backend="hw",
            terrain_name=terrain.name,
            terrain_text=text,
            params=point,
            kind="run",
        )
        session.add(record)
        session.flush()
        run_id = record.id
    return db, run_id, result


def test_a_recorded_run_is_drawn_and_set_beside_its_simulation(hardware_db, tmp_path):
    db, run_id, recorded = hardware_db
    plot = tmp_path / "hw.png"
    drawn = run_allibot("replay", str(run_id), "--db", str(db), "--plot", str(plot), "--json")
    assert drawn.returncode == 0, drawn.stderr
    data = json.loads(drawn.stdout)
    assert data["backend"] == "hw" and data["simulated"] is None and data["reproduced"] is None
    assert data["stored"]["outcome"] == recorded.outcome
    assert plot.stat().st_size > 20_000

    both = run_allibot(
        "replay", str(run_id), "--db", str(db), "--backend", "sim", "--json",
        "--plot", str(tmp_path / "gap.png"),
    )  # fmt: skip
    assert both.returncode == 0, both.stderr
    data = json.loads(both.stdout)
    # This recording came from the simulator with the same seed: no reality gap at all.
    assert data["simulated"]["speed_cm_s"] == pytest.approx(recorded.speed_cm_s, abs=0)
    assert data["simulated"]["samples"] == len(recorded.trajectory.t_s)
    assert (tmp_path / "gap.png").stat().st_size > 20_000


def test_a_recorded_run_becomes_an_animated_floor_plot(hardware_db, tmp_path):
    from PIL import Image

    db, run_id, recorded = hardware_db
    gif = tmp_path / "hw.gif"
    proc = run_allibot("replay", str(run_id), "--db", str(db), "--video", str(gif))
    assert proc.returncode == 0, proc.stderr
    with Image.open(gif) as image:
        assert image.n_frames == pytest.approx(recorded.trajectory.t_s[-1] * 15 + 1, abs=2)
        assert image.size == (480, 360)


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["99999"], ["run 99999: no such run", "stored ids run from 1 to"]),
        (["--study", STUDY], ["give a RUN_ID, or --study NAME and --trial N"]),
        (["--study", "nope", "--trial", "0"], ["--study 'nope'", STUDY]),
        (["--study", STUDY, "--trial", "77"], ["--trial 77", "trials: 0, 1, 2, 3"]),
        (["--study", STUDY, "--trial", "0", "--repeat", "5"], ["--repeat 5", "repeats 0, 1"]),
        (["1", "--video", "run.avi"], ["--video run.avi", "FILE.mp4 or FILE.gif"]),
        (["1", "--plot", "run.jpg"], ["--plot run.jpg", "FILE.png"]),
        (["1", "--backend", "hw"], ["--backend 'hw'", "allowed: sim"]),
        (["1", "--terrain", "gone.yaml"], ["--terrain gone.yaml: no such terrain file"]),
        (["1", "--terrain", "nowhere"], ["--terrain 'nowhere'", "flat-high-friction"]),
    ],
)
def test_bad_replay_requests_get_one_line(tuned_study, tmp_path, args, fragments):  # noqa: F811
    from tests.conftest import assert_user_error

    proc = run_allibot("replay", *args, "--db", str(tuned_study.db), cwd=tmp_path)
    assert_user_error(proc, *fragments)


def test_replay_of_an_empty_or_missing_database(tmp_path):
    from tests.conftest import assert_user_error

    assert_user_error(
        run_allibot("replay", "1", "--db", "missing.db", cwd=tmp_path),
        "--db missing.db: no such database file",
    )
    assert run_allibot("db", "upgrade", "--db", "empty.db", cwd=tmp_path).returncode == 0
    assert_user_error(
        run_allibot("replay", "1", "--db", "empty.db", cwd=tmp_path),
        "run 1: no such run; none stored",
    )


def test_a_run_cut_short_by_ctrl_c_is_compared_over_what_was_stored(tuned_study, tmp_path):  # noqa: F811
    """The episode loop's own Ctrl-C path (KeyboardInterrupt during a tick) makes the run."""
    from allibot_cli.backends import load_backend
    from allibot_cli.config.loading import parse_terrain
    from allibot_cli.core.episode import RepeatInterrupted, run_episode
    from allibot_cli.core.params import GaitParams
    from allibot_cli.store import open_store, record_from_result, storage_url

    db = tmp_path / "aborted.db"
    shutil.copy(tuned_study.db, db)
    text = tuned_study.terrain.read_text()
    terrain = parse_terrain(text, "course")
    point = terrain.gait_point()

    def interrupt_at_one_second(t: float, remaining: float) -> None:
        if t >= 1.0:
            raise KeyboardInterrupt

    plant = load_backend("sim").create_plant(terrain)
    try:
        with pytest.raises(RepeatInterrupted) as caught:
            run_episode(
                plant, terrain, GaitParams.from_symbols(point), 99, on_tick=interrupt_at_one_second
            )
    finally:
        plant.close()
    aborted = caught.value.result
    assert aborted.outcome == "aborted"
    with open_store(storage_url(db)) as store, store.session() as session:
        record = record_from_result(
            aborted, repeat_index=0, backend="sim", terrain_name=terrain.name,
            terrain_text=text, params=point, kind="run",
        )  # fmt: skip
        session.add(record)
        session.flush()
        run_id = record.id

    proc = run_allibot("replay", str(run_id), "--db", str(db), "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["max_deviation"] == 0.0 and data["reproduced"] is True
    assert data["simulated"]["samples"] > data["stored"]["samples"] == len(aborted.trajectory.t_s)
    assert any("aborted after" in note for note in data["notes"])
