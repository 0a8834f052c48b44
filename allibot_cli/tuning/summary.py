"""The lines ``allibot tune`` prints when it ends: the study, the best points, what was done."""

from __future__ import annotations

from allibot_cli.store import display_url
from allibot_cli.tuning.best import PointResult
from allibot_cli.tuning.service import TuneResult


def _point(p: PointResult) -> str:
    params = ", ".join(f"{k}={v:.3g}" for k, v in sorted(p.params.items()))
    return (
        f"trial {p.trial_number}: {params}  {p.mean_cm_s:.2f} ± {p.sd_cm_s:.2f} cm/s "
        f"over {p.n} repeat{'s' if p.n != 1 else ''}"
    )


def summary_lines(result: TuneResult) -> list[str]:
    s = result.settings
    lines = [
        f"study {result.study_name} in {display_url(result.url)}: {result.complete}/{s.budget} "
        f"evaluations complete ({result.measured_repeats} repeats; sampler {s.sampler}, "
        f"K_S {s.seed_points}, K {s.repeats} per point, seed {s.seed})",
    ]
    rec = result.recovery
    if rec.failed_stale:
        lines.append(
            f"resumed: trials {', '.join(map(str, rec.failed_stale))} had been left running "
            "and were failed; their points were evaluated again"
        )
    lines.append(
        f"this run: {result.trials_run} evaluations, {result.repeats_run} repeats run, "
        f"{result.repeats_reused} reused from interrupted trials"
    )
    best = result.best
    if best.best_observed is None:
        lines.append("no complete evaluation yet")
        return lines
    lines.append(f"best observed  {_point(best.best_observed)}")
    robust = best.robust_best
    assert robust is not None
    lines.append(
        f"robust best    {_point(robust)}  (95% lower bound of its mean {robust.lcb_cm_s:.2f} "
        f"cm/s; repeat noise {best.pooled_sd_cm_s:.2f} cm/s pooled over the study)"
    )
    return lines


def interruption_message(result: TuneResult) -> str:
    parts = []
    for r in result.reports:
        if r.interrupted_trial is not None:
            aborted = (
                f", its repeat {r.aborted_repeat} stored as aborted"
                if r.aborted_repeat is not None
                else ""
            )
            parts.append(f"trial {r.interrupted_trial} interrupted{aborted}")
    done = f"{result.complete}/{result.settings.budget} evaluations complete"
    what = "; ".join(parts) or "stopped between trials"
    return f"interrupted: {what}; {done}; run the same command again to continue"
