"""Statistics over runs: per-solver aggregates and the cascade compared with iCAT.

The aggregate follows qpbenchmark: the shifted geometric mean (SGM,
:func:`benchmarks.metrics.shifted_geometric_mean`, shift :data:`benchmarks.metrics.SGM_SHIFT_US`)
of each exercise's median step time, over the exercises every solver ran without error, and
its ratio to the best solver's, ``(SGM + s)/(SGM_best + s)``.
"""

from __future__ import annotations

import math

import numpy as np

from .format import finite
from .metrics import SGM_SHIFT_US, shifted_geometric_mean


def common_scenarios(result) -> list[str]:
    """The exercises every solver ran without error."""
    by_solver = {s: [r.row for r in result.records if r.solver == s] for s in result.solvers}
    return [
        sc.name
        for sc in result.scenarios
        if all(
            any(r["scenario"] == sc.name and not r["error"] for r in rows)
            for rows in by_solver.values()
        )
    ]


def _pooled(result, solver: str) -> np.ndarray:
    times = [rec.step_time for rec in result.records if rec.solver == solver]
    return np.concatenate(times) if times else np.zeros(0)


def _solver_aggregate(result, solver: str, common: list[str]) -> dict:
    rows = [r.row for r in result.records if r.solver == solver]
    ok = [r for r in rows if not r["error"]]
    on_common = [r for r in ok if r["scenario"] in common]
    pooled = _pooled(result, solver)
    sampled = sum(r.get("opt_sampled", 0) or 0 for r in ok)
    optimal = sum(
        (r.get("opt_lex_optimal_pct", 0) or 0) * (r.get("opt_sampled", 0) or 0) / 100 for r in ok
    )
    jumps = [j for j in (r.get("jump_transition_max", math.nan) for r in ok) if finite(j)]
    # a run on a shortened horizon has no verdict (success None, "" once stored): not counted
    judged = [r for r in rows if isinstance(r.get("success"), bool)]
    passed = sum(r["success"] for r in judged)
    return {
        "solver": solver,
        "runs": len(rows),
        "judged": len(judged),
        "errors": len(rows) - len(ok),
        "stopped": sum(bool(r.get("stopped")) for r in ok),  # state not finite: a failed run
        "passed": passed,
        "success_rate": 100.0 * passed / len(judged) if judged else math.nan,
        "sgm_step_us": shifted_geometric_mean([r["step_median_us"] for r in on_common]),
        "sgm_solve_us": shifted_geometric_mean([r["solve_median_us"] for r in on_common]),
        "pooled_median_us": float(np.median(pooled) * 1e6) if pooled.size else math.nan,
        "pooled_p95_us": float(np.percentile(pooled, 95) * 1e6) if pooled.size else math.nan,
        "lex_optimal_pct": 100.0 * optimal / sampled if sampled else math.nan,
        "jump_transition_median": float(np.median(jumps)) if jumps else math.nan,
        "fallbacks": sum(int(r.get("fallbacks", 0) or 0) for r in ok),
    }


def aggregate(result) -> tuple[list[dict], int]:
    """Per-solver aggregate rows and the number of exercises every solver ran without error."""
    common = common_scenarios(result)
    out = [_solver_aggregate(result, s, common) for s in result.solvers]
    for key in ("sgm_step_us", "sgm_solve_us"):
        best = min((a[key] for a in out if not math.isnan(a[key])), default=1)
        for a in out:
            a[key.replace("_us", "_rel")] = (a[key] + SGM_SHIFT_US) / (best + SGM_SHIFT_US)
    return out, len(common)


def best_cascade(records, scenario: str) -> str | None:
    """The cascade solver to compare with iCAT in ``scenario``: passing first, then fastest."""
    rows = [
        r.row
        for r in records
        if r.scenario == scenario and r.row["method"] == "cascade" and not r.row["error"]
    ]
    if not rows:
        return None
    rows.sort(key=lambda r: (not r.get("success", False), r.get("step_median_us", math.inf)))
    return rows[0]["solver"]


def time_shares(result, scenario: str) -> dict[str, tuple[float, float, float]]:
    """Per solver, the % of the median step in kinematics / task assembly / solve."""
    out = {}
    for r in result.records:
        row = r.row
        if r.scenario != scenario or row["error"]:
            continue
        k, t, s = row["kinematics_median_us"], row["task_median_us"], row["solve_median_us"]
        total = k + t + s
        if total > 0:
            out[r.solver] = (100 * k / total, 100 * t / total, 100 * s / total)
    return out
