"""Judging a run: every criterion of its scenario, comparisons with their baseline missions.

Kept apart from :mod:`.criteria` (the metrics and the criterion type, which the scenario
loader needs) because a comparison criterion runs its baseline mission through the simulator,
and the simulator depends on the loader: here the dependency points one way only.
"""

from __future__ import annotations

from . import spec
from .criteria import judged, succeeded
from .simulator import Simulation
from .solvers import make_solver

__all__ = ["evaluate_all", "judged", "run_baseline", "succeeded"]


def evaluate_all(scenario, traj, solver: str | None = None, baselines=None) -> list[dict]:
    """Every criterion of ``scenario`` on ``traj``. A comparison criterion uses
    ``baselines[name]`` if given, else runs the baseline scenario with ``solver`` (a
    :func:`make_solver` name) on ``traj``'s horizon; with neither it is not judged."""
    baselines = dict(baselines or {})
    results = []
    for c in scenario.criteria:
        if c.baseline is not None and c.baseline not in baselines and solver is not None:
            baselines[c.baseline] = run_baseline(c.baseline, solver, traj, scenario.dt)
        results.append(c.evaluate(traj, baselines.get(c.baseline) if c.baseline else None))
    return results


def run_baseline(name: str, solver: str, traj, dt: float):
    """Run scenario ``name`` with ``solver`` for as long as ``traj`` lasted."""
    duration = traj.columns["t"].size * dt
    return Simulation(spec.load(name), make_solver(solver)).run(duration)
