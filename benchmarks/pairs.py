"""One benchmark run — a (scenario, solver) pair — as a self-contained, picklable task.

:func:`run_pair` is what every executor of :mod:`benchmarks.parallel` calls: it depends on its
:class:`PairTask` only, so the row and the trajectory are the same whichever process, machine
or order runs it (apart from the measured times). It does what the benchmark asks of each pair:

1. a short warm-up run (imports, the JIT compile or the load of numba's cache, first steps),
   timed and reported apart (``warmup_*`` columns), never mixed into the step times; then the
   timed run with every step kept;
2. the run's metrics (:mod:`benchmarks.metrics`) and its per-level optimality gaps at every
   ``every``-th step outside transitions (:mod:`benchmarks.optimality`);
3. the solver against DAQP's hierarchical mode on ``n_daqp`` stacks sampled from its own run
   (:func:`benchmarks.yardstick.daqp_ratio`: ``daqp_*`` columns);
4. for the solver whose hierarchies feed the time breakdown, up to ``n_stacks`` sampled stacks.

The trajectory comes back with its columns only (the per-step solver records stay in the
worker: they are large and only the stacks sampled from them are needed).
"""

from __future__ import annotations

import dataclasses
import functools
import time
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from hqp.scenarios import spec
from hqp.scenarios.solvers import parse

from . import metrics, optimality, solvers, yardstick
from .parallel import single_threaded_blas
from .results import Record

if TYPE_CHECKING:
    from hqp.scenarios.simulator import Trajectory
    from hqp.scenarios.spec import Scenario

#: Simulated seconds of the discarded warm-up run of each (scenario, solver).
WARMUP_S = 0.05


@dataclass
class PairTask:
    """Everything one run needs: the scenario object, the solver name and the settings."""

    scenario: Scenario
    solver: str
    horizon: float  # simulated seconds
    quick: bool
    every: int  # optimality stride
    n_stacks: int = 0  # stacks to sample for the time breakdown (0: none)
    n_daqp: int = 0  # stacks to time against DAQP's hierarchical mode (0: none)

    @property
    def n_steps(self) -> int:
        return int(round(self.horizon / self.scenario.dt))


@dataclass
class PairOutcome:
    """What a run sends back: the record, the trajectory columns (None on error), stacks."""

    record: Record
    trajectory: Trajectory | None = None  # with steps == []: the columns only
    stacks: list = field(default_factory=list)


def run_pair(task: PairTask, tick=None) -> PairOutcome:
    """Run one pair; ``tick(n)`` (in-process only) reports simulated steps as they happen."""
    with single_threaded_blas():
        return _run(task, tick or (lambda n=1: None))


def _run(task: PairTask, tick) -> PairOutcome:
    from hqp.scenarios.simulator import Simulation

    sc, name = task.scenario, task.solver
    base = {
        "scenario": sc.name,
        "solver": name,
        "method": parse(name).method,
        "backend": parse(name).backend or "",
        "mode": "quick" if task.quick else "full",
        "horizon_s": task.horizon,
        "error": "",
    }
    warm = warm_up(sc, name, task.horizon)
    done = 0

    def count(n=1):
        nonlocal done
        done += n
        tick(n)

    wall_start = time.perf_counter()
    try:
        traj = Simulation(sc, solvers.make(name)).run(task.horizon, keep_steps=True, progress=count)
    except Exception as exc:  # a failing solver is a result, not a crash
        tick(max(0, task.n_steps - done))
        row = {**base, **warm, "error": f"{type(exc).__name__}: {exc}", "success": False}
        row["failed_at_s"] = done * sc.dt  # the step that raised
        row["wall_s"] = time.perf_counter() - wall_start
        return PairOutcome(Record(sc.name, name, row))
    tick(max(0, task.n_steps - done))  # the mission may end before the horizon
    wall = time.perf_counter() - wall_start
    row = {**base, **metrics.run_metrics(traj, sc), **warm}
    _judge(row, sc, traj, name)
    row["hierarchy_rows"], row["hierarchy_levels"] = metrics.hierarchy_size(traj.steps)
    references = [solver for _, solver in solvers.references_for(name)]
    opt_summary, per_level = optimality.evaluate_run(traj, sc, references, task.every)
    row.update(opt_summary)
    row["wall_s"] = wall
    for p in per_level:
        p.update(scenario=sc.name, solver=name)
    record = Record(
        sc.name,
        name,
        row,
        per_level,
        np.asarray(traj.columns["step_time"], dtype=float).copy(),
        np.asarray(traj.columns["solve_time"], dtype=float).copy(),
    )
    if task.n_daqp:
        row.update(daqp_columns(name, sample_stacks(traj, sc, task.n_daqp)))
    stacks = sample_stacks(traj, sc, task.n_stacks) if task.n_stacks else []
    traj.steps = []  # keep the columns only (figures); free the per-step records
    return PairOutcome(record, traj, stacks)


def warm_up(sc, name: str, horizon: float) -> dict:
    """Run the discarded warm-up and return its ``warmup_*`` columns (s): building the solver
    (imports), its first step's solve (JIT compile or cache load on the first call in this
    process, else a cold solve) and the whole warm-up run (model build included)."""
    from hqp.scenarios.simulator import Simulation

    nan = float("nan")
    out = {"warmup_build_s": nan, "warmup_first_solve_s": nan, "warmup_s": nan}
    start = time.perf_counter()
    try:
        solver = solvers.make(name)
        out["warmup_build_s"] = time.perf_counter() - start
        traj = Simulation(sc, solver).run(min(WARMUP_S, horizon))
        solve = np.asarray(traj.columns["solve_time"], dtype=float)
        if solve.size:
            out["warmup_first_solve_s"] = float(solve[0])
    except Exception:  # the timed run reports the problem
        pass
    out["warmup_s"] = time.perf_counter() - start
    return out


def daqp_columns(name: str, stacks: list) -> dict:
    """The ``daqp_*`` columns of a run: a fresh solver ``name`` against DAQP's hierarchical mode
    on ``stacks`` (:func:`benchmarks.yardstick.daqp_ratio`); empty when DAQP is unavailable."""
    if not stacks:
        return {}
    d = yardstick.daqp_ratio(solvers.make(name), stacks)
    if not d["available"]:
        return {}
    return {
        "daqp_stacks": d["n"],
        "daqp_solve_median_us": d["solve_median_us"],
        "daqp_solve_p95_us": d["solve_p95_us"],
        "daqp_median_us": d["daqp_median_us"],
        "daqp_p95_us": d["daqp_p95_us"],
        "daqp_ratio": d["ratio"],
        "daqp_not_optimal": d["daqp_not_optimal"],
    }


#: Trajectories (without their steps) of this process's runs, by (scenario, solver, steps):
#: the baselines of comparison criteria (q9 and q8-single-phase compare with q8). A process
#: that has not run the baseline runs it (:func:`hqp.scenarios.judge.evaluate_all`): the same
#: numbers whichever worker runs which pair.
_RUNS: dict = {}


@functools.cache
def _baseline_names() -> frozenset:
    return frozenset(c.baseline for n in spec.scenario_names() for c in spec.load(n).criteria)


def _judge(row: dict, sc, traj, solver: str) -> None:
    """Criteria with their baselines, "reached at" times, and no verdict on a shortened horizon
    (docs/fidelity.md): ``success`` and ``pass_*`` are None when the run is not judged."""
    from hqp.scenarios import judge

    steps = traj.columns["t"].size
    if sc.name in _baseline_names():
        _RUNS[sc.name, solver, steps] = dataclasses.replace(traj, steps=[])
    baselines = {c.baseline: _RUNS.get((c.baseline, solver, steps)) for c in sc.criteria}
    baselines = {k: v for k, v in baselines.items() if k is not None and v is not None}
    with warnings.catch_warnings():  # an all-NaN selection yields NaN, which fails the criterion
        warnings.simplefilter("ignore", RuntimeWarning)
        results = judge.evaluate_all(sc, traj, solver, baselines)
    judged = judge.judged(traj, sc.duration, sc.dt)
    for r in results:
        key = metrics.slug(r["name"])
        row[f"crit_{key}"], row[f"reached_{key}"] = r["value"], r["reached_at"]
        row[f"pass_{key}"] = r["passed"] if judged else None
    row["judged"] = judged
    row["success"] = judge.succeeded(traj, results) if judged else None
    row["criteria_passed"] = f"{sum(r['passed'] for r in results)}/{len(results)}"


def sample_stacks(traj, sc, n: int) -> list:
    """Up to ``n`` defining hierarchies, evenly spaced over the steps outside transitions."""
    mask = metrics.transition_mask(traj, sc)[: len(traj.steps)]
    candidates = np.flatnonzero(~mask)
    if candidates.size == 0 or n <= 0:
        return []
    pick = candidates[np.unique(np.linspace(0, candidates.size - 1, n).astype(int))]
    return [traj.steps[int(i)].levels for i in pick if traj.steps[int(i)].levels]
