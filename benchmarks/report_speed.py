"""How long `allibot report --out` takes on 5 studies of 15 evaluations (target: under 10 s).

The database is built the way `allibot tune` writes one, through the same functions (Optuna
trials with allibot's study settings and user attributes, one ``allibot_runs`` row per repeat
from :func:`allibot_cli.store.record_from_result`), but without tuning 225 episodes: a pool of
real simulated episodes (the 1 m course of each built-in terrain's first land terrain, 20 s
timeout, different gait points) is run once and its results are stored as the repeats.

    .venv/bin/python benchmarks/report_speed.py [--studies 5] [--evaluations 15] [--repeats 3]

Prints one JSON object: build time, and the report's wall time in-process (gather, table, figures
and documents) and end to end through the `allibot` console script.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TERRAINS = ("flat-low-friction", "flat-high-friction", "slope+5", "slope-5", "swim")


def episode_pool(size: int, timeout_s: float) -> list[tuple[dict[str, float], object]]:
    """``size`` real episodes on flat ground at spread-out gait points."""
    import numpy as np
    import yaml

    from allibot_cli.backends import load_backend
    from allibot_cli.config.loading import parse_terrain, terrain_text
    from allibot_cli.core.episode import run_episode
    from allibot_cli.core.params import GaitParams

    data = yaml.safe_load(terrain_text("flat-high-friction"))
    data["course"]["timeout_s"] = timeout_s
    terrain = parse_terrain(yaml.safe_dump(data), "benchmark course")
    rng = np.random.default_rng(7)
    plant = load_backend("sim").create_plant(terrain)
    pool = []
    try:
        for k in range(size):
            tuned = {
                "A_K": float(rng.uniform(10, 35)),
                "A_B": float(rng.uniform(0, 40)),
                "T": float(rng.uniform(2, 6)),
            }
            point = terrain.gait_point(tuned)
            pool.append((point, run_episode(plant, terrain, GaitParams.from_symbols(point), k)))
    finally:
        plant.close()
    return pool


def build_database(url: str, studies: int, evaluations: int, repeats: int, pool) -> None:
    import optuna
    from optuna.distributions import FloatDistribution

    from allibot_cli.config.loading import load_terrain, terrain_text
    from allibot_cli.core.objective import mean_speed, sd_speed
    from allibot_cli.store import open_store, record_from_result, terrain_sha256
    from allibot_cli.tuning.settings import TuneOptions, new_settings

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    with open_store(url) as store:
        storage = store.optuna_storage()
        for s in range(studies):
            name = TERRAINS[s % len(TERRAINS)]
            terrain, text = load_terrain(name), terrain_text(name)
            settings = new_settings(
                terrain,
                terrain_sha256(text),
                "sim",
                TuneOptions(budget=evaluations, repeats=repeats),
            )
            study_name = f"{name}-sim" if s < len(TERRAINS) else f"{name}-sim-{s}"
            study = optuna.create_study(
                study_name=study_name, storage=storage, direction="maximize"
            )
            for key, value in settings.to_user_attrs().items():
                study.set_user_attr(key, value)
            space = {k: FloatDistribution(lo, hi) for k, (lo, hi) in settings.search_space.items()}
            for i in range(evaluations):
                point, _ = pool[i % len(pool)]
                tuned = {
                    k: min(max(point[k], lo), hi) for k, (lo, hi) in settings.search_space.items()
                }
                attrs = {}
                if i == 0 and terrain.baseline is not None:
                    full = terrain.gait_point(terrain.baseline)
                    tuned = {k: v for k, v in full.items() if k in settings.search_space}
                    attrs = {"origin": "baseline"}
                params = {**settings.fixed_params, **tuned}
                # The point as the sampler would have proposed it; the report reads it back.
                study.enqueue_trial(tuned, user_attrs=attrs)
                trial = study.ask(fixed_distributions=space)
                trial.set_user_attr("point_number", trial.number)
                results = [pool[(i * repeats + k) % len(pool)][1] for k in range(repeats)]
                ids = []
                with store.session() as session:
                    for k, result in enumerate(results):
                        record = record_from_result(
                            result,
                            repeat_index=k,
                            backend="sim",
                            terrain_name=terrain.name,
                            terrain_text=text,
                            params=params,
                            study_name=study_name,
                            trial_number=trial.number,
                            point_number=trial.number,
                        )
                        session.add(record)
                        session.flush()
                        ids.append(record.id)
                speeds = [r.speed_cm_s for r in results]
                trial.set_user_attr("speeds_cm_s", speeds)
                trial.set_user_attr("mean_speed_cm_s", mean_speed(speeds))
                trial.set_user_attr("sd_speed_cm_s", sd_speed(speeds))
                trial.set_user_attr("run_ids", ids)
                study.tell(trial, mean_speed(speeds))
        storage.engine.dispose()


def _children_cpu() -> float:
    """CPU seconds of every finished child process (the report's figure workers, the CLI)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--studies", type=int, default=5)
    parser.add_argument("--evaluations", type=int, default=15)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--pool", type=int, default=6, help="real episodes to run")
    parser.add_argument("--timeout", type=float, default=20.0, help="episode timeout (s)")
    parser.add_argument("--keep", type=Path, help="also copy the database here")
    args = parser.parse_args()

    from allibot_cli.store import storage_url

    with tempfile.TemporaryDirectory(prefix="allibot-report-bench-") as tmp:
        db = Path(tmp) / "bench.db"
        url = storage_url(db)
        t0 = time.perf_counter()
        pool = episode_pool(args.pool, args.timeout)
        t1 = time.perf_counter()
        build_database(url, args.studies, args.evaluations, args.repeats, pool)
        t2 = time.perf_counter()

        from allibot_cli.report import gather_report, text_table, write_report

        if args.keep is not None:
            shutil.copy(db, args.keep)
        t3, c3, k3 = time.perf_counter(), time.process_time(), _children_cpu()
        report = gather_report(url)
        text_table(report.studies)
        t4 = time.perf_counter()
        written = write_report(report, Path(tmp) / "out-inprocess")
        t5, c5, k5 = time.perf_counter(), time.process_time(), _children_cpu()

        allibot = Path(sys.executable).with_name("allibot")
        k6 = _children_cpu()
        t6 = time.perf_counter()
        proc = subprocess.run(
            [str(allibot), "report", "--db", str(db), "--out", str(Path(tmp) / "out-cli")],
            capture_output=True,
            text=True,
        )
        t7 = time.perf_counter()
        cli_cpu = _children_cpu() - k6
        if proc.returncode != 0:
            raise SystemExit(proc.stderr)
        samples = sum(len(r.trajectory.t_s) for _, r in pool) / len(pool)
        print(
            json.dumps(
                {
                    "studies": len(report.studies),
                    "evaluations_per_study": args.evaluations,
                    "repeats": args.repeats,
                    "mean_trajectory_samples": round(samples),
                    "figures": len(written.figures),
                    "episode_pool_s": round(t1 - t0, 2),
                    "build_database_s": round(t2 - t1, 2),
                    "gather_and_table_s": round(t4 - t3, 3),
                    "figures_and_documents_s": round(t5 - t4, 3),
                    "report_in_process_s": round(t5 - t3, 3),
                    "report_in_process_cpu_s": round(c5 - c3 + k5 - k3, 3),
                    "report_cli_end_to_end_s": round(t7 - t6, 3),
                    "report_cli_cpu_s": round(cli_cpu, 3),
                    "load_average_1min": round(os.getloadavg()[0], 2),
                    "cpus": os.cpu_count(),
                    "target_s": 10.0,
                    "met": (t7 - t6) < 10.0,
                },
                indent=2,
            )
        )


if __name__ == "__main__":
    main()
