"""The bench's terminal table and ``bench.json``."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any


def _num(x: float | None, fmt: str = ".2f") -> str:
    return "-" if x is None or not math.isfinite(x) else format(x, fmt)


def _count(n: int, word: str) -> str:
    return f"{n} {word}{'s' if n != 1 else ''}"


def table_lines(result: dict[str, Any]) -> list[str]:
    ref = result["reference"]
    params = ", ".join(f"{k}={v:.3g}" for k, v in sorted(ref["params"].items()))
    s = result["settings"]
    lines = [
        f"bench {result['terrain']}: {s['seeds']} seeds per sampler and K_S, "
        f"{_count(s['repeats'], 'repeat')} per evaluation, chosen points re-evaluated "
        f"{_count(s['reevaluate_repeats'], 'time')} with fresh seeds",
        f"reference {ref['speed_cm_s']:.2f} cm/s at {params} (best re-evaluated mean; "
        f"best single trial mean {_num(ref['best_trial_mean_cm_s'])} cm/s)",
        "",
        f"{'sampler':<8} {'K_S':>3} {'K_E':>4}  {'fraction of reference':<24} "
        f"{'evals to ' + format(s['target_fraction'], '.0%'):>12}  {'studies':>7}",
    ]
    for row in result["summary"]:
        f = row["fraction"]
        frac = f"{_num(f['median'])} [{_num(f['q1'])}, {_num(f['q3'])}]"
        ks = "-" if row["seed_points"] is None else str(row["seed_points"])
        evals = row["median_evaluations_to_target"]
        evals_text = "-" if evals is None else f"{evals:g}"
        reached = f"{row['reached_target']}/{row['studies']}"
        lines.append(
            f"{row['sampler']:<8} {ks:>3} {row['budget']:>4}  {frac:<24} "
            f"{evals_text:>7} ({reached:>5})  {row['studies']:>7}"
        )
    rec = result["recommendation"]
    lines += [
        "",
        "fraction: median [interquartile range] over seeds of the chosen point's re-evaluated "
        "speed / reference; evals: median evaluations until the best so far reached it "
        "(studies that got there)",
        f"recommended for {rec['sampler']}: K_E = {rec['budget']}, K_S = {rec['seed_points']} "
        f"(median fraction {_num(rec['median_fraction'])}); rule: {rec['rule']}",
        result["soundness"],
    ]
    if result["reevaluation"]["seeds_shared_with_sweep"]:
        lines.append(
            f"warning: {result['reevaluation']['seeds_shared_with_sweep']} re-evaluation seeds "
            "were also used by the sweep"
        )
    return lines


def write_json(result: dict[str, Any], path: Path) -> Path:
    from allibot_cli.store import json_safe

    path.write_text(json.dumps(json_safe(result), indent=1, allow_nan=False) + "\n", "utf-8")
    return path
