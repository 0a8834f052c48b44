"""`allibot bench` on the real simulator, at a reduced scale (budgets 6 and 10, 1 repeat).

One sequence of runs checks the machinery end to end:
1. a bench with 2 seeds runs to the end;
2. the same bench with 3 seeds is killed (SIGKILL to every process) part-way;
3. run again, it finishes without repeating any finished study or re-evaluation;
then every figure of bench.json is recomputed from Optuna's trials and allibot's runs.
"""

from __future__ import annotations

import json
import math
import os
import signal
import sqlite3
import subprocess
import time

import numpy as np
import pytest
import yaml

from tests.conftest import ALLIBOT, assert_user_error, run_allibot
from tests.tuning.course import short_course

BUDGETS = (6, 10)


def bench_args(course, seeds: int, *extra: str) -> list[str]:
    return [
        "bench",
        "--terrain",
        str(course),
        "--budgets",
        ",".join(map(str, BUDGETS)),
        "--seed-points",
        "3",
        "--samplers",
        "gp,random",
        "--seeds",
        str(seeds),
        "--repeats",
        "1",
        "--reevaluate-repeats",
        "2",
        "--workers",
        "2",
        *extra,
    ]


def study_rows(db) -> dict[str, dict[str, object]]:
    """Per study: complete trial count and the ids of its run rows (read with plain sqlite3)."""
    if not db.is_file():
        return {}
    with sqlite3.connect(db) as con:
        tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if not {"studies", "trials", "allibot_runs"} <= tables:
            return {}  # the bench has not created its tables yet
        complete = dict(
            con.execute(
                "SELECT s.study_name, COUNT(t.trial_id) FROM studies s LEFT JOIN trials t "
                "ON t.study_id = s.study_id AND t.state = 'COMPLETE' GROUP BY s.study_name"
            ).fetchall()
        )
        runs: dict[str, list[int]] = {}
        for name, run_id in con.execute("SELECT study_name, id FROM allibot_runs ORDER BY id"):
            runs.setdefault(name, []).append(run_id)
    return {n: {"complete": c, "runs": runs.get(n, [])} for n, c in complete.items()}


def wait_for(predicate, timeout: float, proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(f"bench ended before it could be killed: {proc.stderr.read()}")
        if predicate():
            return
        time.sleep(0.3)
    pytest.fail("bench did not get part-way in time")


def robust_best_trial(values: list[float], speeds: list[list[float]], numbers: list[int]) -> int:
    """The LCB criterion written out independently of allibot_cli.tuning.best."""
    dof = sum(len(s) - 1 for s in speeds if len(s) >= 2)
    var = sum((len(s) - 1) * np.var(s, ddof=1) for s in speeds if len(s) >= 2)
    sigma = math.sqrt(var / dof) if dof else 0.0
    lcb = [np.mean(s) - 1.645 * sigma / math.sqrt(len(s)) for s in speeds]
    return max(range(len(values)), key=lambda i: (lcb[i], -numbers[i]))


@pytest.mark.slow
def test_bench_resumes_after_a_kill_and_its_json_matches_the_storage(tmp_path):
    import optuna
    from optuna.trial import TrialState

    from allibot_cli.config.loading import load_terrain

    course = short_course(tmp_path)
    db = tmp_path / "allibot-bench.db"

    # 1. Two seeds, to the end.
    first = run_allibot(*bench_args(course, 2), cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    assert db.is_file(), "the bench's studies go to allibot-bench.db by default"
    assert not (tmp_path / "allibot.db").exists(), "the user's tuning database is not touched"
    assert "recommended for gp: K_E = " in first.stdout
    after_first = study_rows(db)
    sweep_first = {n: r for n, r in after_first.items() if "/seed" in n}
    assert len(sweep_first) == 4 and all(r["complete"] == 10 for r in sweep_first.values())

    # 2. Three seeds, killed (every process, as a crash would) once the new studies are under way.
    proc = subprocess.Popen(
        [str(ALLIBOT), *bench_args(course, 3)],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        wait_for(
            lambda: any(
                n.endswith("seed2") and r["complete"] >= 2 for n, r in study_rows(db).items()
            ),
            timeout=240,
            proc=proc,
        )
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    killed = study_rows(db)
    cut_short = [n for n, r in killed.items() if n.endswith("seed2") and r["complete"] < 10]
    assert cut_short, "the kill should have left a study part-way"

    # 3. The same command again finishes the bench.
    out = tmp_path / "out"
    applied = tmp_path / "recommended.yaml"
    third = run_allibot(
        *bench_args(course, 3, "--out", str(out), "--apply", str(applied)), cwd=tmp_path
    )
    assert third.returncode == 0, third.stderr
    assert "4 of 6 studies already finished; not run again" in third.stderr
    final = study_rows(db)
    for name, rows in after_first.items():
        # Finished studies and earlier re-evaluations: no new trial, no new run row.
        if "/seed" in name:
            assert final[name] == rows, name
        else:
            assert final[name]["runs"][: len(rows["runs"])] == rows["runs"], name
    for name in cut_short:
        assert final[name]["complete"] == 10, name
        assert final[name]["runs"][: len(killed[name]["runs"])] == killed[name]["runs"]

    # Everything bench.json says, recomputed from the storage.
    result = json.loads((out / "bench.json").read_text())
    assert (out / "convergence.png").stat().st_size > 10_000
    assert (out / "boxplot.png").stat().st_size > 10_000
    storage = f"sqlite:///{db}"
    reeval = optuna.load_study(study_name=result["reevaluation"]["study"], storage=storage)
    reeval_mean = {
        tuple(sorted(t.params.items())): float(np.mean(t.user_attrs["speeds_cm_s"]))
        for t in reeval.get_trials(states=(TrialState.COMPLETE,))
    }
    reeval_seeds = {
        s for t in reeval.get_trials(states=(TrialState.COMPLETE,)) for s in t.user_attrs["seeds"]
    }
    sweep = [s for s in result["studies"] if s["role"] == "sweep"]
    assert len(sweep) == 6
    chosen_means, candidates, sweep_seeds = [], [], set()
    for entry in sweep:
        trials = sorted(
            optuna.load_study(study_name=entry["name"], storage=storage).get_trials(
                states=(TrialState.COMPLETE,)
            ),
            key=lambda t: t.number,
        )
        values = [t.value for t in trials]
        assert entry["trial_numbers"] == [t.number for t in trials]
        assert entry["values_cm_s"] == pytest.approx(values)
        sweep_seeds |= {s for t in trials for s in t.user_attrs["seeds"]}
        candidates += [(t.value, tuple(sorted(t.params.items()))) for t in trials]
        for at in entry["budgets"]:
            b = at["budget"]
            i = robust_best_trial(
                values[:b],
                [t.user_attrs["speeds_cm_s"] for t in trials[:b]],
                [t.number for t in trials[:b]],
            )
            assert at["chosen_trial"] == trials[i].number
            key = tuple(sorted(trials[i].params.items()))
            assert at["reevaluated_mean_cm_s"] == pytest.approx(reeval_mean[key])
            chosen_means.append(reeval_mean[key])
    top3 = [k for _, k in sorted(set(candidates), reverse=True)[:3]]
    reference = max(chosen_means + [reeval_mean[k] for k in top3])
    assert result["reference"]["speed_cm_s"] == pytest.approx(reference)
    assert not reeval_seeds & sweep_seeds, "re-evaluations use fresh seeds"
    # Each point re-evaluated once: distinct points, and R run rows per point.
    reeval_trials = reeval.get_trials(states=(TrialState.COMPLETE,))
    assert len(reeval_mean) == len(reeval_trials)
    assert len(final[result["reevaluation"]["study"]]["runs"]) == 2 * len(reeval_trials)
    assert result["reevaluation"]["seeds_shared_with_sweep"] == 0

    for row in result["summary"]:
        members = [
            s
            for s in sweep
            if s["sampler"] == row["sampler"] and s["seed_points"] == row["seed_points"]
        ]
        assert len(members) == 3
        fractions = [
            next(a for a in s["budgets"] if a["budget"] == row["budget"])["reevaluated_mean_cm_s"]
            / reference
            for s in members
        ]
        q1, med, q3 = np.percentile(fractions, [25, 50, 75])
        assert (row["fraction"]["median"], row["fraction"]["q1"], row["fraction"]["q3"]) == (
            pytest.approx(med),
            pytest.approx(q1),
            pytest.approx(q3),
        )
        shown = f"{row['sampler']:<8}"
        assert any(
            line.startswith(shown) and f"{med:.2f} [{q1:.2f}, {q3:.2f}]" in line
            for line in third.stdout.splitlines()
        ), (row, third.stdout)

    rec = result["recommendation"]
    copy = load_terrain(str(applied))
    assert (copy.optimiser.budget, copy.optimiser.seed_points) == (
        rec["budget"],
        rec["seed_points"],
    )
    assert copy.search_space == load_terrain(str(course)).search_space
    assert (
        yaml.safe_load(applied.read_text())["course"]
        == yaml.safe_load(course.read_text())["course"]
    )


def test_bench_refuses_bad_input_before_running(cli, tmp_path):
    course = short_course(tmp_path)
    assert_user_error(
        cli("bench", "--terrain", str(course), "--samplers", "gp,bogus"),
        "--samplers",
        "bogus",
        "allowed: gp, tpe, random, cmaes",
    )
    assert_user_error(
        cli("bench", "--terrain", str(course), "--budgets", "10,x"), "--budgets", "'x'"
    )
    assert_user_error(
        cli("bench", "--terrain", str(course), "--budgets", "2,10", "--seed-points", "3"),
        "budget 2 is smaller than --seed-points 3",
    )
    assert_user_error(
        cli("bench", "--terrain", str(course), "--apply", str(course)), "terrain file itself"
    )
    assert not (tmp_path / "allibot-bench.db").exists()


@pytest.mark.slow
def test_ctrl_c_stops_the_bench_with_a_way_to_continue(tmp_path):
    course = short_course(tmp_path)
    db = tmp_path / "allibot-bench.db"
    args = ["bench", "--terrain", str(course), "--budgets", "6", "--samplers", "random"]
    args += ["--seeds", "1", "--repeats", "1", "--reevaluate-repeats", "1"]
    proc = subprocess.Popen(
        [str(ALLIBOT), *args],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    wait_for(
        lambda: any(r["complete"] >= 1 for r in study_rows(db).values()),
        timeout=120,
        proc=proc,
    )
    proc.send_signal(signal.SIGINT)  # to the bench process only: it passes it on
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    # multiprocessing's resource tracker (its own process) may add a warning after allibot's
    # line as it cleans up at exit; allibot's own last line is the one a user acts on.
    ours = [ln for ln in stderr.strip().splitlines() if "resource_tracker" not in ln]
    last = ours[-1]
    assert last.startswith("error: interrupted") and "run the same command again" in last
    ((name, stopped),) = study_rows(db).items()
    assert stopped["complete"] < 6

    again = run_allibot(*args, cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    final = study_rows(db)
    assert final[name]["complete"] == 6
    assert final[name]["runs"][: len(stopped["runs"])] == stopped["runs"]
