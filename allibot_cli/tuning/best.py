"""Which point is "best": the robust criterion, shown beside the best observed mean.

The best observed point is the one with the highest mean speed over its repeats. With 3 noisy
repeats a lucky point can top that list, so allibot also reports the **robust best**: the
visited point with the highest lower confidence bound of its mean speed,

    LCB_i = mean_i - z * s_i / sqrt(n_i),      z = 1.645 (one-sided 95 %),

n_i the point's measured repeats. A 3-sample standard deviation is itself too noisy to trust
(and a single repeat has none), so s_i is *moderated* towards the standard deviation pooled over
every point with at least two repeats, sigma (Smyth's moderated variance, prior weight
PRIOR_DOF = 2 degrees of freedom):

    s_i^2 = ((n_i - 1) * sd_i^2 + PRIOR_DOF * sigma^2) / (n_i - 1 + PRIOR_DOF)

A point whose repeats disagree, or that was measured only once, is trusted less than one whose
repeats agree. Without any repeated point there is no noise estimate: sigma is 0 and the two
criteria agree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

Z_ONE_SIDED_95 = 1.645
PRIOR_DOF = 2.0


@dataclass(frozen=True)
class PointResult:
    trial_number: int
    params: dict[str, float]  # the tuned parameters, config units
    speeds_cm_s: tuple[float, ...]  # measured repeats only
    lcb_cm_s: float = math.nan

    @property
    def n(self) -> int:
        return len(self.speeds_cm_s)

    @property
    def mean_cm_s(self) -> float:
        return sum(self.speeds_cm_s) / self.n if self.n else math.nan

    @property
    def sd_cm_s(self) -> float:
        if self.n < 2:
            return 0.0
        m = self.mean_cm_s
        return math.sqrt(sum((v - m) ** 2 for v in self.speeds_cm_s) / (self.n - 1))


@dataclass(frozen=True)
class BestPoints:
    best_observed: PointResult | None
    robust_best: PointResult | None
    pooled_sd_cm_s: float
    points: tuple[PointResult, ...]


def pooled_sd(points: list[PointResult]) -> float:
    dof = sum(p.n - 1 for p in points if p.n >= 2)
    if dof == 0:
        return 0.0
    return math.sqrt(sum((p.n - 1) * p.sd_cm_s**2 for p in points if p.n >= 2) / dof)


def moderated_sd(point: PointResult, sigma: float) -> float:
    dof = point.n - 1
    return math.sqrt((dof * point.sd_cm_s**2 + PRIOR_DOF * sigma**2) / (dof + PRIOR_DOF))


def best_points(points: list[PointResult], z: float = Z_ONE_SIDED_95) -> BestPoints:
    points = [p for p in points if p.n > 0]
    sigma = pooled_sd(points)
    scored = tuple(
        PointResult(
            p.trial_number,
            p.params,
            p.speeds_cm_s,
            p.mean_cm_s - z * moderated_sd(p, sigma) / math.sqrt(p.n),
        )
        for p in points
    )
    if not scored:
        return BestPoints(None, None, sigma, scored)
    observed = max(scored, key=lambda p: (p.mean_cm_s, -p.trial_number))
    robust = max(scored, key=lambda p: (p.lcb_cm_s, -p.trial_number))
    return BestPoints(observed, robust, sigma, scored)


def point_results(study: Any) -> list[PointResult]:
    """The complete trials of an allibot study, as points with their measured repeats."""
    from optuna.trial import TrialState

    out = []
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        speeds = t.user_attrs.get("speeds_cm_s")
        if speeds is None:  # a trial told by something else than allibot: its value only
            speeds = [t.value]
        finite = tuple(float(v) for v in speeds if v is not None and math.isfinite(v))
        out.append(PointResult(t.number, dict(t.params), finite))
    return out
