"""A study's settings: what defines its objective, and how it is optimised.

They are stored as Optuna study user attributes when the study is created, so that the file
alone says what was tuned and how, and so that running the same command again continues the
same study. Options a user gives on a later run must agree with them; only the budget may grow.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from typing import Any

from allibot_cli.errors import UsageError

SAMPLERS = ("gp", "tpe", "random", "cmaes")


@dataclass(frozen=True)
class StudySettings:
    terrain_name: str
    terrain_sha256: str
    search_space: dict[str, tuple[float, float]]  # tuned symbol -> (low, high), config units
    fixed_params: dict[str, float]  # every other gait symbol, config units
    backend: str
    sampler: str  # one of SAMPLERS
    budget: int  # K_E: complete trials the study ends with
    seed_points: int  # K_S: random points before the model takes over
    deterministic: bool  # K_D
    repeats: int  # K: episodes per point
    seed: int  # repeat seeds and sampler seeds derive from it

    def to_user_attrs(self) -> dict[str, Any]:
        attrs = asdict(self)
        attrs["search_space"] = {k: [lo, hi] for k, (lo, hi) in self.search_space.items()}
        return attrs

    @classmethod
    def from_user_attrs(cls, attrs: Mapping[str, Any]) -> StudySettings:
        fields = {k: attrs[k] for k in cls.__dataclass_fields__}
        fields["search_space"] = {
            k: (float(v[0]), float(v[1])) for k, v in attrs["search_space"].items()
        }
        fields["fixed_params"] = {k: float(v) for k, v in attrs["fixed_params"].items()}
        return cls(**fields)

    def describe_space(self) -> str:
        return ", ".join(
            f"{k} [{lo:g}, {hi:g}]" for k, (lo, hi) in sorted(self.search_space.items())
        )

    def describe_fixed(self) -> str:
        return ", ".join(f"{k}={v:g}" for k, v in sorted(self.fixed_params.items()))


@dataclass(frozen=True)
class TuneOptions:
    """What the user asked for; ``None`` means "the study's, else the terrain's default"."""

    budget: int | None = None
    seed_points: int | None = None
    repeats: int | None = None
    sampler: str | None = None
    deterministic: bool | None = None
    seed: int | None = None


def check_sampler(name: str) -> str:
    if name not in SAMPLERS:
        raise UsageError(f"--sampler {name!r}: unknown sampler; allowed: {', '.join(SAMPLERS)}")
    return name


def new_settings(
    terrain: Any, terrain_sha: str, backend: str, options: TuneOptions
) -> StudySettings:
    """Settings of a new study: the options given, else the terrain file's defaults."""
    opt, ev = terrain.optimiser, terrain.evaluation
    tuned = terrain.search_space.tuned
    point = terrain.gait_point()
    settings = StudySettings(
        terrain_name=terrain.name,
        terrain_sha256=terrain_sha,
        search_space={k: (float(b.low), float(b.high)) for k, b in tuned.items()},
        fixed_params={k: float(v) for k, v in point.items() if k not in tuned},
        backend=backend,
        sampler=check_sampler(options.sampler or opt.sampler),
        budget=options.budget if options.budget is not None else opt.budget,
        seed_points=options.seed_points if options.seed_points is not None else opt.seed_points,
        deterministic=opt.deterministic if options.deterministic is None else options.deterministic,
        repeats=options.repeats if options.repeats is not None else ev.repeats,
        seed=options.seed if options.seed is not None else 0,
    )
    check_counts(settings)
    return settings


def check_counts(settings: StudySettings) -> None:
    if settings.budget < 1:
        raise UsageError(f"--budget {settings.budget}: must be at least 1")
    if settings.seed_points < 1:
        raise UsageError(f"--seed-points {settings.seed_points}: must be at least 1")
    if settings.budget < settings.seed_points:
        raise UsageError(
            f"--budget {settings.budget} is smaller than --seed-points {settings.seed_points}; "
            "the budget must be at least the number of seed points"
        )
    if not 1 <= settings.repeats <= 100:
        raise UsageError(f"--repeats {settings.repeats}: must be between 1 and 100")


def resumed_settings(
    study_name: str, stored: StudySettings, wanted: StudySettings, options: TuneOptions
) -> StudySettings:
    """The stored settings, checked against this run's; the budget may be raised.

    ``wanted`` is what a new study would get from this run's terrain and options. A different
    search space, fixed parameters or backend would mix two objectives in one study and is
    refused; so is an explicitly given option that differs from the stored one.
    """
    if stored.search_space != wanted.search_space:
        raise UsageError(
            f"study {study_name!r} searches {stored.describe_space()}, but terrain "
            f"{wanted.terrain_name!r} now gives {wanted.describe_space()}; a study cannot change "
            "its search space: give --study NEW_NAME to start another"
        )
    if stored.fixed_params != wanted.fixed_params:
        raise UsageError(
            f"study {study_name!r} fixes {stored.describe_fixed()}, but terrain "
            f"{wanted.terrain_name!r} now fixes {wanted.describe_fixed()}; a study cannot change "
            "its search space: give --study NEW_NAME to start another"
        )
    if stored.backend != wanted.backend:
        raise UsageError(
            f"study {study_name!r} runs on backend {stored.backend!r}, not {wanted.backend!r}; "
            "give --study NEW_NAME to start another"
        )
    for flag, attr in (
        ("--sampler", "sampler"),
        ("--seed-points", "seed_points"),
        ("--repeats", "repeats"),
        ("--deterministic", "deterministic"),
        ("--seed", "seed"),
    ):
        given = getattr(options, attr)
        if given is not None and given != getattr(stored, attr):
            raise UsageError(
                f"{flag} {given}: study {study_name!r} was created with {flag} "
                f"{getattr(stored, attr)}; leave it out to continue the study, or give "
                "--study NEW_NAME to start another"
            )
    settings = stored
    if options.budget is not None:
        settings = replace(stored, budget=options.budget)
        check_counts(settings)
    return settings
