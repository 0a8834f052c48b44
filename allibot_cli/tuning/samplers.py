"""Optuna samplers by allibot's names: gp (the paper's GP Bayesian optimisation), tpe, random,
cmaes.

``gp`` is Optuna's ``GPSampler`` with ``n_startup_trials`` = K_S random seed points and
``deterministic_objective`` = K_D. Its acquisition is log expected improvement (qLogEI while
other trials are running, which it treats as pending points); the paper used MATLAB's
expected-improvement-plus, which Optuna has no equivalent of.
"""

from __future__ import annotations

import logging
import warnings

import numpy as np

from allibot_cli.tuning.settings import StudySettings, check_sampler


def sampler_seed(study_seed: int, trial_number: int) -> int:
    """The sampler's seed for proposing trial ``trial_number``: same history, same proposal."""
    state = np.random.SeedSequence([study_seed, 0x5A4D, trial_number]).generate_state(1)
    return int(state[0] & 0x7FFFFFFF)


# GPSampler's model is tiny (tens of points, a few dimensions): torch's thread pool costs more
# than it gives. Measured with benchmarks/tune_overhead.py on 2 shared cores: median proposal at
# 15 trials 0.12 s with 1 thread against 0.31 s with 2.
GP_TORCH_THREADS = 1


def limit_torch_threads(threads: int = GP_TORCH_THREADS) -> None:
    import torch

    torch.set_num_threads(threads)


def make_sampler(settings: StudySettings, seed: int):
    # Optuna warns at import that without greenlet GPSampler optimises its acquisition
    # sequentially; benchmarks/tune_overhead.py measured that fast enough (and steadier).
    logging.getLogger("optuna._gp.batched_lbfgsb").setLevel(logging.ERROR)
    import optuna

    name = check_sampler(settings.sampler)
    with warnings.catch_warnings():
        # deterministic_objective is flagged experimental; it is the paper's K_D.
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        if name == "gp":
            return optuna.samplers.GPSampler(
                n_startup_trials=settings.seed_points,
                deterministic_objective=settings.deterministic,
                seed=seed,
            )
        if name == "tpe":
            return optuna.samplers.TPESampler(n_startup_trials=settings.seed_points, seed=seed)
        if name == "cmaes":
            return optuna.samplers.CmaEsSampler(n_startup_trials=settings.seed_points, seed=seed)
        return optuna.samplers.RandomSampler(seed=seed)
