"""Where the solve time goes, and DAQP's hierarchical mode as a yardstick, on sampled stacks.

The stacks are the defining hierarchies of steps sampled (outside transitions) from the run of
the largest exercise hierarchy. Each stack is solved ``repeats`` times per method and the fastest
repetition kept (the machine is shared; the minimum is the least noisy estimate of the cost).

* **Per-level breakdown**: the solvers time themselves (:mod:`hqp.protocol`):
  ``Solution.level_times`` holds one wall time per level and, last, the minimum-norm level
  (the cascade's final level, iCAT's damping task); ``Solution.active_sets`` the active rows
  of each level. *other* is the rest of the ``solve`` call (validating, stacking, slack
  bookkeeping). Nothing here re-runs a solver's loop; a solver that does not report level
  times leaves them NaN. The compiled cascade kernel (``kernel="numba"``, what the missions
  run) times its levels inside its one compiled call (the cycle counter, :mod:`hqp._clock`;
  its Python driver is in *other*), and reports each level's ``Solution.status``
  (``closed-form``, ``active-set``, ``locked``) and which path answered
  (``Solution.extras["kernel"]``: ``numba`` or ``fallback``, ``"warm"``): ``status`` and
  ``paths`` below hold their shares, for every solver.
* **DAQP hierarchical**: ``daqp.solve(None, None, A, bupper, blower, sense, break_points)``
  with every row soft (``sense = 8``), bounds ``±1e30`` for free sides and ``break_points`` the
  cumulative row count of each level, i.e. DAQP's own lexicographic LDP solver on the same
  rows. Its answer is compared with the cascade reference too (its soft-constraint mode is
  approximate and it is not reliable on rank-deficient stacks, so it is a yardstick only).
"""

from __future__ import annotations

import math
import time
from collections import Counter, defaultdict

import numpy as np

from hqp import hierarchy
from hqp.backends import daqp_rows

from .optimality import meaningful, squared_residuals, unified_index

#: DAQP's row sense of a soft (least-squares) row in its hierarchical mode.
DAQP_SOFT = 8
#: DAQP's exit flag of an optimal solve.
DAQP_OPTIMAL = 1


def daqp_problem(levels):
    """``(A, bupper, blower, sense, break_points)`` of DAQP's hierarchical mode for ``levels``."""
    stacked = [hierarchy.stack(level) for level in levels]
    M = np.vstack([s.J for s in stacked])
    lower = np.concatenate([s.lower for s in stacked])
    upper = np.concatenate([s.upper for s in stacked])
    A, bu, bl, sense = daqp_rows(M, lower, upper, M.shape[1], sense=DAQP_SOFT)
    breaks = np.cumsum([s.m for s in stacked]).astype(np.intc)
    return A, bu, bl, sense, breaks


def daqp_hierarchical(levels):
    """Solve with DAQP's hierarchical mode: ``(x, exitflag, wall_time_s, internal_time_s)``."""
    import daqp

    A, bu, bl, sense, breaks = daqp_problem(levels)  # fresh arrays: DAQP may modify them
    start = time.perf_counter()
    x, _, exitflag, info = daqp.solve(None, None, A, bu, bl, sense, breaks)
    wall = time.perf_counter() - start
    internal = float(info.get("solve_time", 0.0)) + float(info.get("setup_time", 0.0))
    return np.asarray(x, dtype=float), int(exitflag), wall, internal


def _keyed(levels, index):
    return [index.get(level[0].name, k + 1) for k, level in enumerate(levels)]


def fastest_solve(solver, levels, repeats: int):
    """The fastest of ``repeats`` solves: ``(wall_s, solution)``."""
    best = None
    for _ in range(repeats):
        start = time.perf_counter()
        sol = solver.solve(levels)
        wall = time.perf_counter() - start
        if best is None or wall < best[0]:
            best = (wall, sol)
    assert best is not None
    return best


def _split(sol, n_levels: int) -> tuple[list[float], float]:
    """``(per-level s, min-norm s)`` from the solution's own ``level_times`` (NaN if absent)."""
    times = getattr(sol, "level_times", None)
    if times is None or len(times) < n_levels:
        return [math.nan] * n_levels, math.nan
    norm = float(times[n_levels]) if len(times) > n_levels else math.nan
    return [float(t) for t in times[:n_levels]], norm


def _active_rows(sol, n_levels: int) -> list[float]:
    sets = getattr(sol, "active_sets", None)
    if sets is None or len(sets) < n_levels:
        return [math.nan] * n_levels
    return [float(np.size(np.flatnonzero(np.asarray(a)))) if np.asarray(a).dtype == bool
            else float(np.size(a)) for a in sets[:n_levels]]  # fmt: skip


def _shares(counter: Counter) -> dict[str, float]:
    total = sum(counter.values())
    return {k: v / total for k, v in counter.most_common()} if total else {}


def _paths(sol, counter: Counter) -> None:
    """Count which path answered: ``Solution.extras["kernel"]`` and its warm start."""
    extras = getattr(sol, "extras", None) or {}
    path = extras.get("kernel")
    if path is not None:
        counter[str(path)] += 1
        counter["warm"] += bool(extras.get("warm", False))
    counter["solves"] += 1


def _method_times(solver, stacks, index, repeats: int) -> dict:
    totals, norms, others = [], [], []
    per_key, active = defaultdict(list), defaultdict(list)
    status: defaultdict[int, Counter] = defaultdict(Counter)
    paths: Counter = Counter()
    failures = 0
    for levels in stacks[:1]:  # untimed: this process's JIT compile or cache load, if any
        try:
            solver.solve(levels)
        except Exception:
            pass
    for levels in stacks:
        try:
            wall, sol = fastest_solve(solver, levels, repeats)
        except Exception:  # a failing stack is counted, never fatal
            failures += 1
            continue
        level_t, norm_t = _split(sol, len(levels))
        totals.append(wall)
        norms.append(norm_t)
        # a solver that times its levels but not the final minimum-norm stage counts it in "other"
        others.append(wall - sum(level_t) - (0.0 if math.isnan(norm_t) else norm_t))
        _paths(sol, paths)
        states = list(getattr(sol, "status", None) or [])
        states += ["–"] * (len(levels) - len(states))
        for key, t, rows, state in zip(_keyed(levels, index), level_t,
                                       _active_rows(sol, len(levels)), states[: len(levels)],
                                       strict=True):  # fmt: skip
            per_key[key].append(t)
            active[key].append(rows)
            status[key][str(state)] += 1
    return {
        "total_us": _median_us(totals),
        "total_p95_us": _pct_us(totals, 95),
        "norm_us": _median_us(norms),
        "other_us": _median_us(others),
        "level_us": {k: _median_us(v) for k, v in per_key.items()},
        "active_rows": {k: _median(v) for k, v in active.items()},
        "status": {k: _shares(v) for k, v in status.items()},
        "paths": dict(paths),
        "failures": failures,
    }


def breakdown(stacks, solver_names, make, scenario, repeats: int = 3) -> dict:
    """Per-method timing of ``stacks`` (lists of levels); see the module docstring.

    Returns ``{"methods": {name: {...}}, "levels": [keys], "n": len(stacks), "repeats": r}``
    where each method has ``total_us`` (median of the whole ``solve`` call), ``norm_us``,
    ``other_us``, ``level_us`` (key → median µs of that level, over the stacks holding it) and
    ``active_rows`` (key → median active rows), ``status`` (key → share of each
    ``Solution.status`` at that level) and ``paths`` (counts of ``solves`` and, for the
    compiled kernel, of the answering path ``numba`` / ``fallback`` and of ``warm`` solves).
    """
    index = unified_index(scenario)
    methods = {name: _method_times(make(name), stacks, index, repeats) for name in solver_names}
    keys = sorted({k for m in methods.values() for k in m["level_us"]})
    return {"methods": methods, "n": len(stacks), "repeats": repeats, "levels": keys}


def daqp_yardstick(stacks, reference, repeats: int = 3) -> dict:
    """DAQP hierarchical on ``stacks``: times and agreement with the reference."""
    try:
        import daqp  # noqa: F401
    except ImportError:
        return {"available": False, "reason": "daqp is not installed"}
    walls, internals, flags, lex_worse, gaps = [], [], 0, 0, []
    for levels in stacks:
        runs = [daqp_hierarchical(levels) for _ in range(repeats)]
        x, flag, _, _ = runs[0]
        walls.append(min(r[2] for r in runs))
        internals.append(min(r[3] for r in runs))
        if flag != DAQP_OPTIMAL:
            flags += 1
        if reference is None:
            continue
        try:
            ref_x = reference.solve(levels).x
        except Exception:
            continue
        r_sol = squared_residuals(levels, x)[:-1]
        r_ref = squared_residuals(levels, ref_x)[:-1]
        diffs = [a - b for a, b in zip(r_sol, r_ref, strict=True)]
        first = next(
            (d for d, r in zip(diffs, r_ref, strict=True) if meaningful(d, r)),
            0.0,
        )
        gaps.append(first)
        lex_worse += first > 0
    return {
        "available": True,
        "n": len(stacks),
        "wall_us": _median_us(walls),
        "wall_p95_us": _pct_us(walls, 95),
        "internal_us": _median_us(internals),
        "not_optimal_flag": flags,
        "lex_worse_steps": lex_worse,
        "first_gap_max": float(max(gaps)) if gaps else math.nan,
    }


def _median_us(values) -> float:
    return float(np.median(values) * 1e6) if len(values) else math.nan


def _pct_us(values, q) -> float:
    return float(np.percentile(values, q) * 1e6) if len(values) else math.nan


def _median(values) -> float:
    finite = [v for v in values if not math.isnan(v)]
    return float(np.median(finite)) if finite else math.nan
