"""A solver against DAQP's hierarchical mode on the same stacks, and its first-call warm-up.

Used per exercise by ``hqp bench`` (:mod:`benchmarks.pairs`) and by ``python -m
hqp.bench.stack_speed`` (docs/benchmark.md):

* :func:`daqp_ratio` — each stack is solved ``repeats`` times by the solver, then ``repeats``
  times by DAQP's hierarchical mode (:func:`benchmarks.timing.daqp_hierarchical`, one C call),
  stack after stack, so both see the same machine load. Per stack the fastest repetition of
  each is kept (the least noisy estimate of its cost on a shared machine); the result is the
  median and p95 over the stacks of each, and ``ratio = median(solver) / median(DAQP)``. The
  solver object is the one given: a warm-starting solver (the compiled cascade) solves stack
  ``i`` first warm from stack ``i − 1``, then warm from itself, as in a control loop. The
  solver's time is its whole ``solve`` call (validation, stacking, the ``Solution``); DAQP's is
  the C call on rows already laid out (``daqp_problem``), which favours DAQP. The first stack is
  solved once, untimed, before anything is timed.
* :func:`first_call` — the seconds of building a solver (module imports: numba and the kernel
  module on the first build in a process) and of its first solve (numba's compile, or the load
  of its on-disk cache, on the first call in a process). Reported apart from every step time;
  the timed runs start after it.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .timing import DAQP_OPTIMAL, daqp_hierarchical, fastest_solve

#: Repetitions per stack and method in :func:`daqp_ratio`.
DAQP_REPEATS = 3


def _untimed_first_solve(solver, stacks) -> None:
    """One solve before any timing, so that no timed call pays a JIT compile or cache load
    (a no-op cost once the process has run the solver)."""
    for levels in stacks[:1]:
        try:
            solver.solve(levels)
        except Exception:  # the timed loop counts the failure
            pass


def daqp_ratio(solver, stacks, repeats: int = DAQP_REPEATS) -> dict:
    """Solver vs DAQP hierarchical on ``stacks`` (see the module docstring).

    Returns ``n`` (stacks timed), ``solve_median_us`` / ``solve_p95_us`` (the solver),
    ``daqp_median_us`` / ``daqp_p95_us``, ``ratio`` and ``daqp_not_optimal`` (stacks where DAQP's
    exit flag was not optimal; its time still counts). ``available`` is False, with a ``reason``,
    when DAQP is not installed or no stack could be timed; a stack the solver fails on is
    counted in ``failures`` and left out of both.
    """
    try:
        import daqp  # noqa: F401
    except ImportError:
        return {"available": False, "reason": "daqp is not installed", "n": 0}
    mine, theirs, not_optimal, failures = [], [], 0, 0
    _untimed_first_solve(solver, stacks)
    for levels in stacks:
        try:
            best, _ = fastest_solve(solver, levels, repeats)
        except Exception:  # a failing stack is counted, never fatal
            failures += 1
            continue
        runs = [daqp_hierarchical(levels) for _ in range(repeats)]
        mine.append(best)
        theirs.append(min(r[2] for r in runs))
        not_optimal += runs[0][1] != DAQP_OPTIMAL
    if not mine:
        return {"available": False, "reason": "no stack could be timed", "n": 0,
                "failures": failures}  # fmt: skip
    med, dmed = float(np.median(mine)), float(np.median(theirs))
    return {
        "available": True,
        "n": len(mine),
        "repeats": repeats,
        "solve_median_us": med * 1e6,
        "solve_p95_us": float(np.percentile(mine, 95)) * 1e6,
        "daqp_median_us": dmed * 1e6,
        "daqp_p95_us": float(np.percentile(theirs, 95)) * 1e6,
        "ratio": med / dmed if dmed > 0 else math.nan,
        "daqp_not_optimal": not_optimal,
        "failures": failures,
    }


def first_call(make, levels) -> dict[str, float]:
    """``{"build_s", "first_solve_s"}``: seconds of ``make()`` and of the first ``solve(levels)``
    of what it built (imports; JIT compile or cache load). See the module docstring."""
    start = time.perf_counter()
    solver = make()
    built = time.perf_counter()
    solver.solve(levels)
    return {"build_s": built - start, "first_solve_s": time.perf_counter() - built}
