"""The benchmark harness: every scenario × solver, metrics, optimality, timing, outputs.

:func:`run_bench` validates everything first (an unknown scenario or solver, a bad number, an
unusable output folder or an unreachable ``--scheduler`` raises an :class:`hqp.HqpError`
subclass before anything runs), then runs every (scenario, solver) pair as an independent task
(:mod:`benchmarks.pairs`: warm-up, timed run, metrics, optimality) on the chosen executor
(:mod:`benchmarks.parallel`: in process, ``--jobs N`` local processes, or a Dask cluster).
Each finished pair is stored at once (:mod:`benchmarks.store`), so ``--resume`` skips what an
interrupted benchmark already finished; when every solver of a scenario is done, the side-by-side
figure of iCAT and the best cascade backend is drawn.

Then, on stacks sampled from the largest exercise hierarchy, the per-level time breakdown and
DAQP's hierarchical mode (:mod:`benchmarks.timing`), and finally ``results.csv`` (one tidy row
per scenario × solver), ``optimality.csv`` (one row per scenario × solver × level),
``summary.json`` and ``report.md`` with its figures. Rows come out in scenario × solver order
whatever order the runs finished in.
"""

from __future__ import annotations

import math
import os
import shlex
import sys
import time
from pathlib import Path

from hqp.scenarios import spec

from . import execution, machine, optimality, parallel, report, results, solvers, store, timing
from .execution import comparison_figure
from .pairs import WARMUP_S, PairTask
from .results import BASE_COLUMNS, BenchResult, Record, result_columns, write_csv
from .stats import best_cascade

# Re-exported for callers of the runner: the tables' definitions live in :mod:`.results`.
__all__ = ["WARMUP_S", "BASE_COLUMNS", "Record", "BenchResult", "run_bench", "resolve_scenarios",
           "best_cascade", "comparison_figure", "result_columns", "write_csv",
           "write_outputs"]  # fmt: skip

#: Optimality sampling stride (every k-th step) in --quick and in full mode.
QUICK_OPT_EVERY = 10
FULL_OPT_EVERY = 1
#: Stacks sampled from the largest exercise for the time breakdown (quick / full).
QUICK_STACKS = 60
FULL_STACKS = 300
#: Stacks sampled from every run and timed against DAQP's hierarchical mode (quick / full).
QUICK_DAQP_STACKS = 20
FULL_DAQP_STACKS = 100


def resolve_scenarios(names) -> tuple[list, dict[str, str]]:
    """Load the requested scenarios (names or YAML paths), or every shipped one.

    A requested scenario that is unknown or malformed raises its :class:`ScenarioError` (an
    :class:`hqp.HqpError`) before anything runs. With the default (every shipped file), a file
    that does not load is skipped and returned in the second value (name → reason), so that one
    broken file does not cost the whole benchmark; the report lists it.
    """
    explicit = bool(names)
    names = list(names) if names else spec.scenario_names()
    if not names:
        raise solvers.BenchError(f"no scenarios found in {spec.SCENARIO_DIR}")
    loaded, seen, broken = [], set(), {}
    for name in names:
        try:
            sc = spec.load(name)
        except spec.ScenarioError as exc:
            if explicit:
                raise
            broken[str(name)] = str(exc)
            print(f"hqp bench: skipping scenario {name}: {exc}", file=sys.stderr)
            continue
        if sc.name not in seen:
            loaded.append(sc)
            seen.add(sc.name)
    if not loaded:
        raise solvers.BenchError(
            "no shipped scenario could be loaded: "
            + "; ".join(f"{k}: {v}" for k, v in broken.items())
        )
    return loaded, broken


def check_out_dir(out, option: str = "--out") -> Path:
    """``out`` as a writable folder (created if missing), or :class:`BenchError`."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise solvers.BenchError(f"{option} {path}: exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise solvers.BenchError(f"{option} {path}: cannot create the folder ({exc})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise solvers.BenchError(f"{option} {path}: folder is not writable")
    return path


def reproduce_command(out, scenarios=None, solver_names=None, quick=False, opt_every=None,
                      duration=None, plots=True, jobs=1) -> str:  # fmt: skip
    parts = ["hqp", "bench"]
    if quick:
        parts.append("--quick")
    if scenarios:
        parts += ["--scenarios", *map(str, scenarios)]
    if solver_names:
        parts += ["--solvers", *solver_names]
    if opt_every is not None:
        parts += ["--opt-every", str(opt_every)]
    if duration is not None:
        parts += ["--duration", f"{duration:g}"]
    if not plots:
        parts.append("--no-plots")
    if jobs > 1:
        parts += ["--jobs", str(jobs)]
    parts += ["--out", str(out)]
    return shlex.join(parts)


def _checked_numbers(quick, opt_every, duration, jobs, stacks, daqp_stacks):
    """``(opt stride, jobs, breakdown stacks, DAQP stacks)``, or :class:`BenchError`."""
    if duration is not None and not (duration > 0 and math.isfinite(duration)):
        raise solvers.BenchError(f"--duration must be a positive number of seconds, got {duration}")
    every = int(opt_every) if opt_every else (QUICK_OPT_EVERY if quick else FULL_OPT_EVERY)
    if every < 1:
        raise solvers.BenchError(f"--opt-every must be ≥ 1, got {opt_every}")
    jobs = parallel.validate_jobs(jobs)
    n_stacks = stacks if stacks is not None else (QUICK_STACKS if quick else FULL_STACKS)
    default_daqp = QUICK_DAQP_STACKS if quick else FULL_DAQP_STACKS
    n_daqp = int(daqp_stacks) if daqp_stacks is not None else default_daqp
    if n_daqp < 0:
        raise solvers.BenchError(f"daqp_stacks must be ≥ 0, got {daqp_stacks}")
    return every, jobs, n_stacks, n_daqp


def _pair_tasks(scenario_list, selection, quick, duration, every, n_stacks, n_daqp):
    """One :class:`PairTask` per scenario × solver, and the solver whose stacks are sampled for
    the time breakdown (the first cascade, else the first solver)."""

    def horizon(sc) -> float:
        if duration is not None:
            return float(duration)
        return float(sc.quick_duration if quick else sc.duration)

    stack_source = next((s for s in selection.solvers if solvers.is_cascade(s)), None)
    stack_source = stack_source or selection.solvers[0]
    tasks = [
        PairTask(
            sc, name, horizon(sc), quick, every, n_stacks if name == stack_source else 0, n_daqp
        )  # fmt: skip
        for sc in scenario_list
        for name in selection.solvers
    ]
    return tasks, stack_source


def _time_largest(result: BenchResult, stacks_largest, selection) -> None:
    """Per-level breakdown, DAQP yardstick and reference agreement on the largest exercise's
    sampled stacks, into ``result``."""
    sc_largest = next(s for s in result.scenarios if s.name == result.largest["scenario"])
    _, ref = solvers.reference_for("icat")
    with parallel.single_threaded_blas():
        result.breakdown = timing.breakdown(
            stacks_largest, selection.solvers, solvers.make, sc_largest
        )
        result.daqp = timing.daqp_yardstick(stacks_largest, ref)
        _, ref_b = solvers.reference_for("cascade:quadprog")
        if ref is not None and ref_b is not None and ref.backend != ref_b.backend:
            result.agreement = optimality.reference_agreement(stacks_largest, ref, ref_b)
            result.agreement["pair"] = f"cascade:{ref.backend} vs cascade:{ref_b.backend}"


def run_bench(
    out,
    scenarios=None,
    solver_names=None,
    quick: bool = False,
    opt_every: int | None = None,
    duration: float | None = None,
    plots: bool = True,
    progress: bool = True,
    stacks: int | None = None,
    log: bool = False,
    jobs: int = 1,
    scheduler: str | None = None,
    resume: bool = False,
    daqp_stacks: int | None = None,
) -> BenchResult:
    """Run the benchmark and write its outputs into ``out``; see the module docstring.

    ``jobs`` local worker processes (or the Dask cluster at ``scheduler``) run the pairs;
    ``resume`` takes the pairs already stored in ``out`` by a benchmark of the same settings.
    """
    start = time.perf_counter()
    scenario_list, broken = resolve_scenarios(scenarios)
    selection = solvers.select(solver_names)
    every, jobs, n_stacks, n_daqp = _checked_numbers(
        quick, opt_every, duration, jobs, stacks, daqp_stacks
    )
    out = check_out_dir(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    tasks, stack_source = _pair_tasks(
        scenario_list, selection, quick, duration, every, n_stacks, n_daqp
    )
    settings = execution.settings(quick, every, n_stacks, tasks, stack_source, n_daqp)
    stored = execution.stored_runs(out, settings, tasks) if resume else {}
    executor = parallel.make_executor(jobs, scheduler)  # connects to the scheduler: may raise
    if not resume:
        store.clear(out)
    store.write_manifest(out, settings)
    shown_jobs = 1 if scheduler else jobs
    command = reproduce_command(
        out, scenarios, solver_names, quick, opt_every, duration, plots, shown_jobs
    )
    result = BenchResult(
        out=out, command=command, quick=quick, scenarios=scenario_list,
        solvers=selection.solvers, skipped_backends=selection.skipped,
        skipped_scenarios=broken, records=[], machine_start=machine.info(), load_end="",
        opt_every=every, executor=executor.description, resumed=len(stored),
    )  # fmt: skip
    outcomes = execution.execute(result, tasks, stored, executor, plots, progress, log, start)
    result.records = [outcomes[(t.scenario.name, t.solver)].record for t in tasks]
    stacks_largest = execution.largest_stacks(result, tasks, outcomes, stack_source)
    if stacks_largest:
        _time_largest(result, stacks_largest, selection)
    result.load_end = machine.load_average()
    result.wall_s = time.perf_counter() - start
    write_outputs(result, plots=plots)
    return result


# -- outputs --------------------------------------------------------------------------------------
def write_outputs(result: BenchResult, plots: bool = True) -> None:
    """The stored results (:func:`results.write`), then ``report.md`` rendered from them."""
    results.write(result)
    report.render_report(result.out, plots=plots)
