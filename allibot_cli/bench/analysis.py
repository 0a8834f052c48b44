"""Every figure of a bench, from the stored studies and re-evaluations (no I/O here).

- **Chosen point** of a study at budget b: the robust best (:mod:`allibot_cli.tuning.best`)
  among its first b complete trials, i.e. the point ``allibot tune --budget b`` would report.
- **Reference**: the best re-evaluated mean speed among every chosen point and the
  :data:`~.plan.REFERENCE_CANDIDATES` best trial means of the sweep and of the dense search.
  Both sides of the fraction are then measured the same way (fresh seeds, R repeats), so a
  fraction does not go above 1 because one trial mean was lucky. The best raw trial mean is
  reported beside it.
- **Fraction** of a study at budget b: the chosen point's re-evaluated mean / the reference.
- **Evaluations to 90 %**: how many of the first b evaluations the study took until its best
  trial mean so far reached 0.9 x the reference (none if it did not).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from allibot_cli.bench.plan import REFERENCE_CANDIDATES, BenchPlan
from allibot_cli.bench.reevaluation import Reevaluation
from allibot_cli.bench.stats import (
    Quartiles,
    best_so_far,
    evaluations_to_reach,
    median_or_none,
    recommend,
)
from allibot_cli.bench.traces import PointKey, StudyTrace, point_key
from allibot_cli.errors import AllibotError
from allibot_cli.tuning.best import Z_ONE_SIDED_95, PointResult, best_points

TARGET_FRACTION = 0.9
SOUNDNESS = (
    "Each study runs to the largest budget only; its first b evaluations answer budget b. "
    "This is sound because no sampler (GP, TPE, random, CMA-ES) looks at the budget when it "
    "proposes a point, so the first b trials of a longer study are distributed exactly as a "
    "study of budget b."
)


class BenchError(AllibotError):
    """The bench cannot score its studies (for example no positive speed was measured)."""


def chosen_point(points: Sequence[PointResult], budget: int) -> PointResult | None:
    """The robust best among the first ``budget`` complete trials; None if there are fewer."""
    if len(points) < budget:
        return None
    return best_points(list(points[:budget])).robust_best


def points_to_reevaluate(plan: BenchPlan, traces: Sequence[StudyTrace]) -> list[dict[str, float]]:
    """Chosen points at every budget, then the reference candidates, each once, in plan order."""
    seen: set[PointKey] = set()
    out: list[dict[str, float]] = []

    def add(params: Mapping[str, float]) -> None:
        key = point_key(params)
        if key not in seen:
            seen.add(key)
            out.append(dict(params))

    for trace in traces:
        if trace.study.role != "sweep":
            continue
        for b in plan.request.budgets:
            chosen = chosen_point(trace.points, b)
            if chosen is not None:
                add(chosen.params)
    for p in reference_candidates(traces):
        add(p.params)
    return out


def reference_candidates(traces: Sequence[StudyTrace]) -> list[PointResult]:
    every = [p for t in traces for p in t.points]
    ranked = sorted(every, key=lambda p: -p.mean_cm_s if math.isfinite(p.mean_cm_s) else math.inf)
    out, seen = [], set()
    for p in ranked:
        if point_key(p.params) not in seen:
            seen.add(point_key(p.params))
            out.append(p)
        if len(out) == REFERENCE_CANDIDATES:
            break
    return out


def _finite(x: float | None) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


def analyse(
    plan: BenchPlan, traces: Sequence[StudyTrace], reevals: Mapping[PointKey, Reevaluation]
) -> dict[str, Any]:
    """The whole bench as a JSON-ready mapping (what ``bench.json`` holds)."""
    req = plan.request
    wanted = {point_key(p) for p in points_to_reevaluate(plan, traces)}
    scored = [reevals[k] for k in wanted if k in reevals and math.isfinite(reevals[k].mean_cm_s)]
    if not scored:
        raise BenchError("no chosen point could be re-evaluated; nothing to score the sweep by")
    ref = max(scored, key=lambda r: (r.mean_cm_s, -r.trial_number))
    reference = ref.mean_cm_s
    if not reference > 0:
        raise BenchError(
            f"the best re-evaluated mean speed on {plan.terrain_name} is {reference:.2f} cm/s; "
            "fractions of a reference need a positive speed (no gait reached forward motion)"
        )
    best_trial = max((v for t in traces for v in t.values if math.isfinite(v)), default=math.nan)
    sweep_seeds = frozenset().union(*(t.seeds for t in traces))
    reeval_seeds = {s for k in wanted if k in reevals for s in reevals[k].seeds}

    studies = []
    for trace in traces:
        entry: dict[str, Any] = {
            "name": trace.study.name,
            "role": trace.study.role,
            "sampler": trace.study.sampler,
            "seed_points": None if trace.study.sampler == "random" else trace.study.seed_points,
            "seed": trace.study.seed,
            "budget": trace.study.budget,
            "trial_numbers": [p.trial_number for p in trace.points],
            "values_cm_s": [_finite(v) for v in trace.values],
            "best_so_far_fraction": [
                _finite(v / reference) for v in best_so_far(trace.values).tolist()
            ],
            "budgets": [],
        }
        if trace.study.role == "sweep":
            for b in req.budgets:
                entry["budgets"].append(_at_budget(trace, b, reference, reevals))
        studies.append(entry)

    sweep = [s for s in studies if s["role"] == "sweep"]
    summary, curves = _summary(plan, sweep), _curves(plan, sweep)
    rec_sampler = plan.recommended_sampler
    medians = {
        (ks, row["budget"]): row["fraction"]["median"]
        for row in summary
        if row["sampler"] == rec_sampler
        for ks in (req.seed_points if rec_sampler == "random" else (row["seed_points"],))
    }
    rec = recommend(medians, gain_threshold=req.gain_threshold)
    return {
        "terrain": plan.terrain_name,
        "terrain_sha256": plan.terrain_sha256,
        "settings": {
            "budgets": list(req.budgets),
            "seed_points": list(req.seed_points),
            "samplers": list(req.samplers),
            "seeds": req.seeds,
            "repeats": plan.repeats,
            "reevaluate_repeats": req.reevaluate_repeats,
            "reference_trials": req.reference_trials,
            "target_fraction": TARGET_FRACTION,
            "gain_threshold": req.gain_threshold,
            "robust_best_z": Z_ONE_SIDED_95,
        },
        "soundness": SOUNDNESS,
        "reference": {
            "speed_cm_s": reference,
            "params": ref.params,
            "reevaluation_trial": ref.trial_number,
            "rule": (
                "the best re-evaluated mean speed (fresh seeds) among every study's chosen "
                f"point and the {REFERENCE_CANDIDATES} best trial means of the sweep and the "
                "dense search"
            ),
            "best_trial_mean_cm_s": _finite(best_trial),
        },
        "reevaluation": {
            "study": plan.reevaluation_study,
            "repeats": req.reevaluate_repeats,
            "points": len(scored),
            "seeds_shared_with_sweep": len(reeval_seeds & sweep_seeds),
        },
        "summary": summary,
        "curves": curves,
        "recommendation": {
            "sampler": rec_sampler,
            "budget": rec.budget,
            "seed_points": rec.seed_points,
            "median_fraction": rec.median_fraction,
            "rule": rec.rule,
        },
        "studies": studies,
    }


def _at_budget(
    trace: StudyTrace, b: int, reference: float, reevals: Mapping[PointKey, Reevaluation]
) -> dict[str, Any]:
    chosen = chosen_point(trace.points, b)
    if chosen is None:
        return {"budget": b, "complete": False}
    reeval = reevals.get(point_key(chosen.params))
    reeval_mean = reeval.mean_cm_s if reeval is not None else math.nan
    observed = max(trace.values[:b])
    return {
        "budget": b,
        "complete": True,
        "chosen_trial": chosen.trial_number,
        "chosen_params": chosen.params,
        "chosen_mean_cm_s": _finite(chosen.mean_cm_s),
        "chosen_lcb_cm_s": _finite(chosen.lcb_cm_s),
        "reevaluation_trial": reeval.trial_number if reeval is not None else None,
        "reevaluated_mean_cm_s": _finite(reeval_mean),
        "fraction": _finite(reeval_mean / reference),
        "best_observed_fraction": _finite(observed / reference),
        "evaluations_to_target": evaluations_to_reach(
            trace.values[:b], TARGET_FRACTION * reference
        ),
    }


def _groups(plan: BenchPlan) -> list[tuple[str, int | None]]:
    out: list[tuple[str, int | None]] = []
    for sampler in plan.request.samplers:
        if sampler == "random":
            out.append((sampler, None))
        else:
            out.extend((sampler, ks) for ks in plan.request.seed_points)
    return out


def _members(sweep: Sequence[dict[str, Any]], sampler: str, ks: int | None) -> list[dict]:
    return [s for s in sweep if s["sampler"] == sampler and s["seed_points"] == ks]


def _summary(plan: BenchPlan, sweep: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for sampler, ks in _groups(plan):
        members = _members(sweep, sampler, ks)
        for i, b in enumerate(plan.request.budgets):
            at = [m["budgets"][i] for m in members if m["budgets"][i]["complete"]]
            fractions = [a["fraction"] for a in at if a["fraction"] is not None]
            observed = [a["best_observed_fraction"] for a in at]
            reached = [a["evaluations_to_target"] for a in at]
            rows.append(
                {
                    "sampler": sampler,
                    "seed_points": ks,
                    "budget": b,
                    "studies": len(at),
                    "fraction": Quartiles.of(fractions).to_dict(),
                    "best_observed_fraction": Quartiles.of(observed).to_dict(),
                    "median_evaluations_to_target": median_or_none(reached),
                    "reached_target": sum(r is not None for r in reached),
                }
            )
    return rows


def _curves(plan: BenchPlan, sweep: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Median and quartiles over seeds of the best-so-far fraction after each evaluation."""
    out = []
    n = plan.max_budget
    for sampler, ks in _groups(plan):
        traces = [m["best_so_far_fraction"][:n] for m in _members(sweep, sampler, ks)]
        traces = [t for t in traces if len(t) == n]
        if not traces:
            continue
        arr = np.array([[math.nan if v is None else v for v in t] for t in traces], dtype=float)
        arr = np.where(np.isfinite(arr), arr, np.nan)
        q1, med, q3 = (np.nanpercentile(arr, q, axis=0) for q in (25, 50, 75))
        out.append(
            {
                "sampler": sampler,
                "seed_points": ks,
                "studies": len(traces),
                "evaluations": list(range(1, n + 1)),
                "median": [_finite(v) for v in med.tolist()],
                "q1": [_finite(v) for v in q1.tolist()],
                "q3": [_finite(v) for v in q3.tolist()],
            }
        )
    return out
