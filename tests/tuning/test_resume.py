"""Nothing lost: SIGKILL at any moment or Ctrl-C, then the same command again."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import time
from pathlib import Path

import optuna
import pytest
from optuna.trial import TrialState

from allibot_cli.store import MEASURED_OUTCOMES, storage_url
from tests.conftest import ALLIBOT, run_allibot
from tests.tuning.course import short_course
from tests.tuning.invariants import assert_study_consistent

BUDGET, REPEATS = 5, 3
TUNE_FLAGS = ("--budget", str(BUDGET), "--seed-points", "2", "--repeats", str(REPEATS))


def start_tune(tmp_path: Path, course: Path, *more: str) -> subprocess.Popen:
    return subprocess.Popen(
        [str(ALLIBOT), "tune", "--terrain", str(course), "--db", "trials.db", *TUNE_FLAGS, *more],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )


def run_rows(db: Path) -> int:
    try:
        con = sqlite3.connect(db, timeout=30)
        try:
            return con.execute("SELECT count(*) FROM allibot_runs").fetchone()[0]
        finally:
            con.close()
    except sqlite3.OperationalError:  # not created yet
        return 0


def wait_until_mid_trial(proc: subprocess.Popen, db: Path, after_rows: int) -> int:
    """Wait until at least ``after_rows`` repeats are stored and a trial is part-way through."""
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        rows = run_rows(db)
        if rows >= after_rows and rows % REPEATS != 0:
            return rows
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.01)
    raise AssertionError("the study never reached the middle of a trial")


@pytest.mark.slow
def test_sigkill_mid_trial_then_rerun(tmp_path):
    course = short_course(tmp_path, timeout_s=6.0)
    db = tmp_path / "trials.db"
    proc = start_tune(tmp_path, course)
    rows = wait_until_mid_trial(proc, db, after_rows=4)
    proc.send_signal(signal.SIGKILL)
    proc.communicate()
    url = storage_url(db)
    killed = optuna.load_study(study_name="short-course-sim", storage=url)
    (running,) = killed.get_trials(states=(TrialState.RUNNING,))

    again = run_allibot(
        "tune",
        "--terrain",
        str(course),
        "--db",
        "trials.db",
        "--budget",
        str(BUDGET),
        cwd=tmp_path,
    )
    assert again.returncode == 0, again.stderr
    assert f"resumed: trials {running.number} had been left running" in again.stdout
    study = assert_study_consistent(url, "short-course-sim", BUDGET, REPEATS)

    failed = study.trials[running.number]
    assert failed.state == TrialState.FAIL and failed.user_attrs["fail_reason"] == "crashed"
    (retry,) = [
        t
        for t in study.trials
        if t.user_attrs.get("point_number") == running.number and t.state == TrialState.COMPLETE
    ]
    assert retry.params == failed.params
    done_before_kill = rows % REPEATS
    assert retry.user_attrs["reused_repeats"] == list(range(done_before_kill))
    assert f"{done_before_kill} reused from interrupted trials" in again.stdout


@pytest.mark.slow
@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_ctrl_c_stops_records_aborted_and_resumes(tmp_path, stop):
    # A goal out of reach: every repeat runs its whole 8 s, so the stop lands mid-repeat.
    course = short_course(tmp_path, timeout_s=8.0, goal_x_m=5.0)
    db = tmp_path / "trials.db"
    proc = start_tune(tmp_path, course)
    rows = wait_until_mid_trial(proc, db, after_rows=1)
    time.sleep(0.1)  # the next repeat is under way
    proc.send_signal(stop)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, (out, err)
    assert "Traceback" not in err, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("error: interrupted: trial ") and "stored as aborted" in last, last
    assert "run the same command again" in last
    assert "evaluations complete" in out  # what was done

    url = storage_url(db)
    study = optuna.load_study(study_name="short-course-sim", storage=url)
    (cut,) = study.get_trials(states=(TrialState.FAIL,))
    assert cut.user_attrs["fail_reason"] == "interrupted"
    assert not study.get_trials(states=(TrialState.RUNNING,))
    con = sqlite3.connect(db)
    outcomes = con.execute(
        "SELECT outcome, travel_time_s FROM allibot_runs WHERE trial_number = ? ORDER BY id",
        (cut.number,),
    ).fetchall()
    con.close()
    assert all(o in MEASURED_OUTCOMES for o, _ in outcomes[:-1])
    assert outcomes[-1][0] == "aborted" and outcomes[-1][1] < 8.0
    assert len(outcomes) == rows % REPEATS + 1
    if stop == signal.SIGTERM:
        return

    again = run_allibot("tune", "--terrain", str(course), "--db", "trials.db", cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert_study_consistent(url, "short-course-sim", BUDGET, REPEATS)


@pytest.mark.slow
def test_ctrl_c_reaches_every_worker(tmp_path):
    course = short_course(tmp_path, timeout_s=20.0)
    db = tmp_path / "trials.db"
    proc = start_tune(tmp_path, course, "--workers", "2")
    wait_until_mid_trial(proc, db, after_rows=1)
    proc.send_signal(signal.SIGINT)  # to the main process only: it passes it on
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, (out, err)
    assert "Traceback" not in err, err

    study = optuna.load_study(study_name="short-course-sim", storage=storage_url(db))
    assert not study.get_trials(states=(TrialState.RUNNING,))
    workers = {t.system_attrs["allibot:pid"] for t in study.trials}
    assert len(workers) == 2
    for pid in workers:  # no worker left behind
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    for t in study.get_trials(states=(TrialState.FAIL,)):
        assert t.user_attrs["fail_reason"] == "interrupted"
    con = sqlite3.connect(db)
    aborted = con.execute("SELECT trial_number FROM allibot_runs WHERE outcome = 'aborted'")
    failed = {t.number for t in study.get_trials(states=(TrialState.FAIL,))}
    assert {n for (n,) in aborted.fetchall()} <= failed
    con.close()
