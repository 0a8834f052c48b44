"""Bench: choose the optimiser's settings (K_E, K_S) in simulation and compare samplers.

- :func:`bench` (:mod:`.service`): the whole sweep, resumable, as one library call;
- :class:`BenchRequest` (:mod:`.plan`): what to sweep; the study names it implies;
- :mod:`.stats`: pure statistics (best so far, quartiles, the recommendation rule);
- :mod:`.analysis`: every figure of ``bench.json`` from the stored studies.

Importing this package imports neither Optuna nor a simulator; the functions do.
"""

from allibot_cli.bench.plan import DEFAULT_BENCH_DB, BenchRequest
from allibot_cli.bench.service import BenchOutcome, bench

__all__ = ["DEFAULT_BENCH_DB", "BenchOutcome", "BenchRequest", "bench"]
