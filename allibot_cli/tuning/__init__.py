"""Tuning: Optuna studies of gait parameters, run by workers into the trial store.

- :func:`tune` (:mod:`.service`): create or continue a study and run it to its budget;
- :class:`StudySettings` (:mod:`.settings`): what a study tunes and how, stored with it;
- :func:`make_sampler` (:mod:`.samplers`): gp (GPSampler), tpe, random, cmaes;
- :func:`best_points` / :func:`point_results` (:mod:`.best`): best observed and robust best;
- :mod:`.recovery`, :mod:`.claims`, :mod:`.worker`: resume after a crash, exact budgets with
  many workers, one worker's loop.

Importing this package imports neither Optuna nor a simulator; the functions do.
"""

from allibot_cli.tuning.best import BestPoints, PointResult, best_points, point_results
from allibot_cli.tuning.samplers import make_sampler, sampler_seed
from allibot_cli.tuning.service import TuneRequest, TuneResult, tune
from allibot_cli.tuning.settings import SAMPLERS, StudySettings, TuneOptions

__all__ = [
    "SAMPLERS",
    "BestPoints",
    "PointResult",
    "StudySettings",
    "TuneOptions",
    "TuneRequest",
    "TuneResult",
    "best_points",
    "make_sampler",
    "point_results",
    "sampler_seed",
    "tune",
]
