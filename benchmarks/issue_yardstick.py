"""Whole-step times of whole missions, runnable in any checkout of hqp — the yardstick of issue #9.

    python benchmarks/issue_yardstick.py q6:cascade q10-small:cascade q10-small:icat

Issue #9's goals are absolute times on the machine where it was measured; later machines are
faster or slower. The code the issue measured (commit f90573d, before ``robots``/``scenarios``
moved under ``hqp``) is therefore run beside this one at the same moment, one checkout pinned
to each core, and the goals are read as ratios to it (docs/performance.md, "Against the code
the issue measured"). This script runs unchanged in both layouts: it uses only the simulator's
own ``step_time`` column. Per ``mission:solver``: steps, median and p95 whole step (µs).
"""

from __future__ import annotations

import sys
import time

import numpy as np


def _api():
    """The scenario loader, simulator and solver factory of whichever layout is installed."""
    try:
        from hqp.scenarios import simulator, spec
        from hqp.scenarios.solvers import make_solver
    except ImportError:  # the issue-time layout: top-level ``scenarios``
        from scenarios import simulator, spec  # type: ignore[import-not-found]

        make_solver = simulator.make_solver
    return spec, simulator, make_solver


def step_times(run: str) -> np.ndarray:
    """The whole-step times (µs) of every step of one whole ``mission:solver`` run."""
    spec, simulator, make_solver = _api()
    mission, solver = run.split(":", 1)
    columns = simulator.Simulation(spec.load(mission), make_solver(solver)).run().columns
    steps = np.asarray(columns["step_time"]) * 1e6
    return steps[np.isfinite(steps)]


def main(runs: list[str]) -> None:
    for run in runs:
        start = time.perf_counter()
        steps = step_times(run)
        print(
            f"{run}: {steps.size} steps, whole step median {np.median(steps):.0f} µs, "
            f"p95 {np.percentile(steps, 95):.0f} µs ({time.perf_counter() - start:.0f} s)",
            flush=True,
        )


if __name__ == "__main__":
    main(sys.argv[1:] or ["q6:cascade", "q10-small:cascade", "q10-small:icat"])
