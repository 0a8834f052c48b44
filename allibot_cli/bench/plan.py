"""What a bench runs: the request as the user gave it, checked, and the studies it implies.

Every (sampler, K_S) gets ``seeds`` studies, each run to the largest budget only; the first b
complete trials of a study answer budget b (see :mod:`.stats` for why that is sound). Random
search ignores K_S, so it gets one set of studies shared by every K_S.

Study names say everything that changes a study, so the same command continues the same
studies and a changed terrain (<sha8>: of its parsed values, so comments do not count) or
repeat count starts new ones beside the old::

    bench/<terrain>@<sha8>/k<K>/<sampler>/ks<K_S>/seed<i>     (random: .../random/seed<i>)
    bench/<terrain>@<sha8>/k<K>/reference-random              (--reference-trials)
    bench/<terrain>@<sha8>/reeval-r<R>                        (re-evaluations, fresh seeds)
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from allibot_cli.errors import UsageError

DEFAULT_BENCH_DB = "allibot-bench.db"
BACKEND = "sim"  # settings are chosen in simulation, as in the paper
# Seed of the dense reference search and of the re-evaluations; the sweep's studies use their
# seed index 0..seeds-1, so these never share repeat seeds with them (checked in the report).
REFERENCE_SEED = 1_000_003
REEVALUATION_SEED = 2_000_003
# Points re-evaluated as reference candidates, best trial means first, besides every chosen point.
REFERENCE_CANDIDATES = 3


@dataclass(frozen=True)
class BenchRequest:
    terrain: str  # a built-in name or a YAML path
    url: str  # from allibot_cli.store.storage_url
    budgets: tuple[int, ...]
    seed_points: tuple[int, ...]
    samplers: tuple[str, ...]
    seeds: int = 10
    repeats: int | None = None  # None: the terrain's evaluation.repeats
    workers: int = 1
    reference_trials: int = 0
    reevaluate_repeats: int = 5
    out: Path | None = None
    apply: Path | None = None
    gain_threshold: float = 0.02


@dataclass(frozen=True)
class PlannedStudy:
    name: str
    sampler: str
    seed_points: int  # K_S the sampler is built with (random: the smallest, unused)
    seed: int
    budget: int
    role: str = "sweep"  # or "reference"


@dataclass(frozen=True)
class BenchPlan:
    request: BenchRequest
    terrain_name: str
    terrain_sha256: str
    repeats: int
    prefix: str
    studies: tuple[PlannedStudy, ...]
    reference: PlannedStudy | None
    reevaluation_study: str
    recommended_sampler: str
    notes: list[str] = field(default_factory=list)

    @property
    def max_budget(self) -> int:
        return max(self.request.budgets)

    def studies_of(self, sampler: str, seed_points: int) -> list[PlannedStudy]:
        """The studies answering (sampler, K_S); random search answers every K_S."""
        return [
            s
            for s in self.studies
            if s.sampler == sampler and (sampler == "random" or s.seed_points == seed_points)
        ]


def parse_int_list(text: str, flag: str, minimum: int = 1) -> tuple[int, ...]:
    """``"10,15,20"`` -> ``(10, 15, 20)``: sorted, without duplicates, each >= ``minimum``."""
    values = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        try:
            value = int(part)
        except ValueError:
            raise UsageError(
                f"{flag} {text!r}: {part!r} is not a whole number; give a comma-separated "
                "list such as 10,15,20"
            ) from None
        if value < minimum:
            raise UsageError(f"{flag} {text!r}: {value} is below the minimum of {minimum}")
        values.append(value)
    if not values:
        raise UsageError(f"{flag} {text!r}: give at least one number, e.g. 10,15,20")
    return tuple(sorted(set(values)))


def parse_samplers(text: str) -> tuple[str, ...]:
    from allibot_cli.tuning.settings import SAMPLERS

    names = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        if part not in SAMPLERS:
            raise UsageError(
                f"--samplers {text!r}: unknown sampler {part!r}; allowed: {', '.join(SAMPLERS)}"
            )
        if part not in names:
            names.append(part)
    if not names:
        raise UsageError(f"--samplers {text!r}: give at least one of {', '.join(SAMPLERS)}")
    return tuple(names)


def check_request(request: BenchRequest) -> None:
    if max(request.budgets) < max(request.seed_points):
        raise UsageError(
            f"--budgets: the largest budget {max(request.budgets)} is smaller than the largest "
            f"--seed-points {max(request.seed_points)}; every study needs its seed points"
        )
    if min(request.budgets) < max(request.seed_points):
        raise UsageError(
            f"--budgets: budget {min(request.budgets)} is smaller than --seed-points "
            f"{max(request.seed_points)}; such a budget would hold only random seed points. "
            "Give budgets of at least the largest seed points"
        )
    if request.seeds < 1:
        raise UsageError(f"--seeds {request.seeds}: must be at least 1")
    if request.workers < 1:
        raise UsageError(f"--workers {request.workers}: must be at least 1")
    if request.repeats is not None and not 1 <= request.repeats <= 100:
        raise UsageError(f"--repeats {request.repeats}: must be between 1 and 100")
    if not 1 <= request.reevaluate_repeats <= 100:
        raise UsageError(
            f"--reevaluate-repeats {request.reevaluate_repeats}: must be between 1 and 100"
        )
    if request.reference_trials < 0:
        raise UsageError(f"--reference-trials {request.reference_trials}: must be 0 or more")
    if request.apply is not None and request.apply.suffix not in (".yaml", ".yml"):
        raise UsageError(f"--apply {request.apply}: give a path ending in .yaml or .yml")


def terrain_model_sha256(terrain: Any) -> str:
    """Hash of what the terrain file means, not how it is written: a comment or a reordered
    key keeps the bench's studies, a changed value starts new ones."""
    canonical = json.dumps(terrain.model_dump(mode="json"), sort_keys=True)
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()


def make_plan(request: BenchRequest) -> BenchPlan:
    """The checked plan; raises UsageError / ConfigError before anything is written."""
    from allibot_cli.config.loading import load_terrain, terrain_text
    from allibot_cli.store import terrain_sha256

    check_request(request)
    terrain = load_terrain(request.terrain)
    sha = terrain_sha256(terrain_text(request.terrain))
    model_sha = terrain_model_sha256(terrain)
    repeats = request.repeats if request.repeats is not None else terrain.evaluation.repeats
    root = f"bench/{terrain.name}@{model_sha[:8]}"
    prefix = f"{root}/k{repeats}"
    budget = max(request.budgets)
    studies = []
    for sampler in request.samplers:
        ks_values = (min(request.seed_points),) if sampler == "random" else request.seed_points
        for ks in ks_values:
            for seed in range(request.seeds):
                where = "random" if sampler == "random" else f"{sampler}/ks{ks}"
                studies.append(
                    PlannedStudy(f"{prefix}/{where}/seed{seed}", sampler, ks, seed, budget)
                )
    reference = None
    if request.reference_trials > 0:
        reference = PlannedStudy(
            f"{prefix}/reference-random",
            "random",
            1,
            REFERENCE_SEED,
            request.reference_trials,
            role="reference",
        )
    wanted = terrain.optimiser.sampler
    recommended = (
        wanted
        if wanted in request.samplers
        else next((s for s in request.samplers if s != "random"), request.samplers[0])
    )
    notes = []
    if recommended != wanted:
        notes.append(
            f"note: the terrain tunes with sampler {wanted!r}, which is not in --samplers; "
            f"K_E and K_S are recommended for {recommended!r}"
        )
    return BenchPlan(
        request=request,
        terrain_name=terrain.name,
        terrain_sha256=sha,
        repeats=repeats,
        prefix=prefix,
        studies=tuple(studies),
        reference=reference,
        reevaluation_study=f"{root}/reeval-r{request.reevaluate_repeats}",
        recommended_sampler=recommended,
        notes=notes,
    )
