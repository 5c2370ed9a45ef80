"""Run a mission from Python (docs/running.md).

>>> from hqp import scenarios
>>> result = scenarios.run("q6", solver="cascade", duration=2.0)
>>> result.passed, result.criteria[0]["value"]
>>> result.trajectory.columns["z"]       # one entry per control step
>>> result.save("runs/q6")               # trajectory.csv + summary.json, as `hqp run`

Underneath: :func:`hqp.scenarios.spec.load` (the YAML file → :class:`Scenario`),
:func:`hqp.scenarios.simulator.make_solver` and :class:`hqp.scenarios.simulator.Simulation`.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

import hqp

from . import spec
from .report import summarize, write_trajectory_csv

if TYPE_CHECKING:
    from .simulator import Trajectory


@dataclass
class RunResult:
    """One mission run: the scenario, the solver name, the trajectory and its summary."""

    scenario: spec.Scenario
    solver: str
    trajectory: Trajectory
    summary: dict
    wall_time: float  # s

    @property
    def passed(self) -> bool:
        """Every criterion of the scenario holds."""
        return bool(self.summary["passed"])

    @property
    def criteria(self) -> list[dict]:
        """Each criterion: name, metric, value, op (below/above), threshold, passed, why."""
        return self.summary["criteria"]

    def column(self, name: str) -> np.ndarray:
        """One logged column (docs/running.md lists them), one entry per control step."""
        columns = self.trajectory.columns
        if name not in columns:
            raise hqp.ConfigurationError(
                f"no column {name!r}; columns: {', '.join(sorted(columns))}"
            )
        return columns[name]

    def save(self, out: str | Path) -> Path:
        """Write ``trajectory.csv`` and ``summary.json`` into the folder ``out`` (created)."""
        from .cli import folder_problem, make_output_folder

        out = Path(out)
        problem = folder_problem(out)
        if problem:
            raise hqp.ConfigurationError(problem)
        make_output_folder(out)
        write_trajectory_csv(self.trajectory, out / "trajectory.csv")
        (out / "summary.json").write_text(json.dumps(self.summary, indent=2))
        return out


def run(
    scenario: str | Path | spec.Scenario,
    solver: str = "cascade",
    *,
    duration: float | None = None,
    quick: bool = False,
    progress: Callable[[int], object] | None = None,
) -> RunResult:
    """Simulate ``scenario`` (a shipped name, a YAML path or a loaded :class:`Scenario`) with
    ``solver`` (``icat``, ``cascade[:BACKEND]``, ``cascade-exact[:BACKEND]``) for ``duration``
    seconds (default: the scenario's; ``quick``: its shortened horizon). ``progress(n)`` is
    called after every control step with ``n = 1`` (e.g. a tqdm bar's ``update``)."""
    from .simulator import Simulation, make_solver

    sc = scenario if isinstance(scenario, spec.Scenario) else spec.load(scenario)
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise hqp.ConfigurationError(f"duration must be a positive number of seconds: {duration}")
    horizon = duration if duration is not None else (sc.quick_duration if quick else None)
    sim = Simulation(sc, make_solver(solver))
    start = time.perf_counter()
    traj = sim.run(horizon, progress=progress)
    wall = time.perf_counter() - start
    return RunResult(sc, solver, traj, summarize(sc, solver, traj, wall), wall)
