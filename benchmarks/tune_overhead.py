"""How much `allibot tune` spends outside the simulator: proposals and database writes.

Prints JSON:
- ``proposal_s``: median and max wall seconds of one ``study.ask`` (GPSampler, the default
  terrain's search space, the claim path allibot uses) with 15 and with 50 complete trials.
  The history is filled with a smooth synthetic speed surface plus noise (the sampler's cost
  depends on the number of points, not on where they came from); each timed proposal is then
  failed, so every one sees the same history.
- ``db``: seconds to store one run row with a real trajectory from the simulator, seconds of
  the per-trial Optuna writes (user attributes and tell), one real repeat's wall time, and the
  database's share of a trial's time (K repeats).

Usage: .venv/bin/python benchmarks/tune_overhead.py [--proposals 7] [--rows 20] [--torch-threads N]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def synthetic_speed(params: dict[str, float], rng: np.random.Generator) -> float:
    a_k, a_b, t = params["A_K"], params["A_B"], params["T"]
    return (
        8.0 - ((a_k - 28) / 10) ** 2 - ((a_b - 20) / 12) ** 2 - (t - 3.2) ** 2 + rng.normal(0, 0.3)
    )


def proposal_times(settings, store, counts: list[int], proposals: int) -> dict[str, dict]:
    import optuna
    from optuna.trial import TrialState

    from allibot_cli.tuning.claims import StudyLock, claim_trial
    from allibot_cli.tuning.samplers import make_sampler, sampler_seed
    from allibot_cli.tuning.worker import distributions_of_settings

    storage = store.optuna_storage()
    study = optuna.create_study(study_name="bench", storage=storage, direction="maximize")
    lock = StudyLock(store, "bench")
    dists = distributions_of_settings(settings)
    rng = np.random.default_rng(0)
    out = {}
    for count in counts:
        while len(study.get_trials(states=(TrialState.COMPLETE,))) < count:
            trial = claim_trial(
                study,
                storage,
                lock,
                10**6,
                dists,
                lambda n: make_sampler(settings, sampler_seed(0, n)),
            )
            study.tell(trial, synthetic_speed(trial.params, rng))
        times = []
        for _ in range(proposals):
            t0 = time.perf_counter()
            trial = claim_trial(
                study,
                storage,
                lock,
                10**6,
                dists,
                lambda n: make_sampler(settings, sampler_seed(0, n)),
            )
            times.append(time.perf_counter() - t0)
            study.tell(trial, state=TrialState.FAIL)
        out[str(count)] = {
            "median_s": statistics.median(times),
            "max_s": max(times),
            "n": len(times),
        }
    return out


def database_times(settings, store, terrain, text, rows: int) -> dict[str, float]:
    import optuna

    from allibot_cli.backends import load_backend
    from allibot_cli.core.episode import run_episode
    from allibot_cli.core.params import GaitParams
    from allibot_cli.store import record_from_result

    plant = load_backend("sim").create_plant(terrain)
    point = terrain.gait_point(terrain.baseline)
    t0 = time.perf_counter()
    result = run_episode(plant, terrain, GaitParams.from_symbols(point), seed=1)
    repeat_s = time.perf_counter() - t0
    plant.close()

    t0 = time.perf_counter()
    for k in range(rows):
        record = record_from_result(
            result,
            repeat_index=k,
            backend="sim",
            terrain_name=terrain.name,
            terrain_text=text,
            params=point,
            study_name="bench-db",
            trial_number=k,
            point_number=k,
        )
        with store.session() as session:
            session.add(record)
            session.flush()
    row_s = (time.perf_counter() - t0) / rows

    storage = store.optuna_storage()
    study = optuna.create_study(study_name="bench-db", storage=storage, direction="maximize")
    t0 = time.perf_counter()
    for _ in range(rows):
        trial = study.ask()
        for key in (
            "point_number",
            "speeds_cm_s",
            "mean_speed_cm_s",
            "sd_speed_cm_s",
            "outcomes",
            "run_ids",
            "seeds",
            "reused_repeats",
        ):
            trial.set_user_attr(key, [1.0, 2.0, 3.0])
        study.tell(trial, 1.0)
    tell_s = (time.perf_counter() - t0) / rows
    trial_s = settings.repeats * repeat_s
    db_per_trial = settings.repeats * row_s + tell_s
    return {
        "row_write_s": row_s,
        "trajectory_samples": len(result.trajectory.t_s),
        "trial_bookkeeping_s": tell_s,
        "repeat_wall_s": repeat_s,
        "repeats_per_trial": settings.repeats,
        "db_fraction_of_trial": db_per_trial / trial_s,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--proposals", type=int, default=7)
    parser.add_argument("--rows", type=int, default=20)
    parser.add_argument("--terrain", default="flat-high-friction")
    parser.add_argument(
        "--torch-threads",
        type=int,
        default=None,
        help="torch threads [default: what allibot tune uses]",
    )
    args = parser.parse_args()

    import optuna
    import torch

    from allibot_cli.tuning.samplers import GP_TORCH_THREADS, limit_torch_threads

    # As a tune worker does, unless told otherwise.
    limit_torch_threads(args.torch_threads or GP_TORCH_THREADS)

    from allibot_cli.config.loading import load_terrain, terrain_text
    from allibot_cli.store import open_store, storage_url, terrain_sha256
    from allibot_cli.tuning.settings import TuneOptions, new_settings

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    terrain = load_terrain(args.terrain)
    text = terrain_text(args.terrain)
    settings = new_settings(terrain, terrain_sha256(text), "sim", TuneOptions())
    with (
        tempfile.TemporaryDirectory() as tmp,
        open_store(storage_url(Path(tmp) / "bench.db")) as store,
    ):
        proposals = proposal_times(settings, store, [15, 50], args.proposals)
        db = database_times(settings, store, terrain, text, args.rows)
    print(
        json.dumps(
            {
                "terrain": terrain.name,
                "sampler": "GPSampler",
                "search_space": {k: list(v) for k, v in settings.search_space.items()},
                "torch_threads": torch.get_num_threads(),
                "proposal_s": proposals,
                "db": db,
                "targets": {"proposal_median_s_at_15": 0.3, "db_fraction_of_trial": 0.05},
                "met": {
                    "proposal_at_15": proposals["15"]["median_s"] <= 0.3,
                    "db_fraction": db["db_fraction_of_trial"] < 0.05
                    and math.isfinite(db["db_fraction_of_trial"]),
                },
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
