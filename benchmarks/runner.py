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

import csv
import json
import math
import os
import shlex
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from hqp.scenarios import spec

from . import execution, machine, optimality, parallel, solvers, store, timing
from .execution import best_cascade, comparison_figure
from .pairs import WARMUP_S, PairTask, Record

# best_cascade and comparison_figure moved to benchmarks.execution; still importable from here.
__all__ = ["WARMUP_S", "Record", "BenchResult", "run_bench", "resolve_scenarios", "best_cascade",
           "comparison_figure"]  # fmt: skip

#: Optimality sampling stride (every k-th step) in --quick and in full mode.
QUICK_OPT_EVERY = 10
FULL_OPT_EVERY = 1
#: Stacks sampled from the largest exercise for the time breakdown (quick / full).
QUICK_STACKS = 60
FULL_STACKS = 300

BASE_COLUMNS = [
    "scenario",
    "solver",
    "method",
    "backend",
    "mode",
    "horizon_s",
    "error",
    "failed_at_s",
    "success",
    "criteria_passed",
    "steps",
    "simulated_s",
    "actions_completed",
    "mission_complete",
    "time_to_complete_s",
    "min_clearance",
    "clearance_margin",
    "joint_margin",
    "max_tilt",
    "jump_max",
    "jump_max_at_s",
    "jump_transition_max",
    "jump_steady_max",
    "peak_linear",
    "peak_angular",
    "peak_joint",
    "step_median_us",
    "step_p95_us",
    "step_max_us",
    "solve_median_us",
    "solve_p95_us",
    "solve_max_us",
    "kinematics_median_us",
    "task_median_us",
    "qp_calls_mean",
    "hierarchy_rows",
    "hierarchy_levels",
    "opt_reference",
    "opt_every",
    "opt_sampled",
    "opt_skipped_transition",
    "opt_ref_failures",
    "opt_ref_fallback",
    "opt_lex_optimal_pct",
    "opt_exact_pct",
    "opt_traded",
    "opt_first_level",
    "opt_first_gap_mean",
    "opt_first_gap_max",
    "opt_ref_worse",
    "wall_s",
]
DYNAMIC_PREFIXES = ("crit_", "pass_", "t_done_", "final_e_", "gap_")



@dataclass
class BenchResult:
    out: Path
    command: str
    quick: bool
    scenarios: list  # Scenario objects, in run order
    solvers: list[str]
    skipped_backends: dict[str, str]
    skipped_scenarios: dict[str, str]
    records: list[Record]
    machine_start: dict
    load_end: str
    opt_every: int
    largest: dict = field(default_factory=dict)
    breakdown: dict = field(default_factory=dict)
    daqp: dict = field(default_factory=dict)
    agreement: dict = field(default_factory=dict)
    comparison_figures: dict = field(default_factory=dict)
    wall_s: float = 0.0
    executor: str = ""  # where the runs ran (parallel.*.description)
    resumed: int = 0  # pairs taken from the store instead of run

    @property
    def rows(self) -> list[dict]:
        return [r.row for r in self.records]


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
) -> BenchResult:
    """Run the benchmark and write its outputs into ``out``; see the module docstring.

    ``jobs`` local worker processes (or the Dask cluster at ``scheduler``) run the pairs;
    ``resume`` takes the pairs already stored in ``out`` by a benchmark of the same settings.
    """
    start = time.perf_counter()
    scenario_list, broken = resolve_scenarios(scenarios)
    selection = solvers.select(solver_names)
    if duration is not None and not (duration > 0 and math.isfinite(duration)):
        raise solvers.BenchError(f"--duration must be a positive number of seconds, got {duration}")
    every = int(opt_every) if opt_every else (QUICK_OPT_EVERY if quick else FULL_OPT_EVERY)
    if every < 1:
        raise solvers.BenchError(f"--opt-every must be ≥ 1, got {opt_every}")
    jobs = parallel.validate_jobs(jobs)
    n_stacks = stacks if stacks is not None else (QUICK_STACKS if quick else FULL_STACKS)
    out = check_out_dir(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)

    def horizon(sc) -> float:
        if duration is not None:
            return float(duration)
        return float(sc.quick_duration if quick else sc.duration)

    stack_source = next((s for s in selection.solvers if solvers.is_cascade(s)), None)
    stack_source = stack_source or selection.solvers[0]
    tasks = [
        PairTask(sc, name, horizon(sc), quick, every, n_stacks if name == stack_source else 0)
        for sc in scenario_list
        for name in selection.solvers
    ]
    settings = execution.settings(quick, every, n_stacks, tasks, stack_source)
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
        out=out,
        command=command,
        quick=quick,
        scenarios=scenario_list,
        solvers=selection.solvers,
        skipped_backends=selection.skipped,
        skipped_scenarios=broken,
        records=[],
        machine_start=machine.info(),
        load_end="",
        opt_every=every,
        executor=executor.description,
        resumed=len(stored),
    )
    outcomes = execution.execute(result, tasks, stored, executor, plots, progress, log, start)
    result.records = [outcomes[(t.scenario.name, t.solver)].record for t in tasks]
    stacks_largest = execution.largest_stacks(result, tasks, outcomes, stack_source)
    if stacks_largest:
        sc_largest = next(s for s in scenario_list if s.name == result.largest["scenario"])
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
    result.load_end = machine.load_average()
    result.wall_s = time.perf_counter() - start
    write_outputs(result, plots=plots)
    return result


# -- outputs --------------------------------------------------------------------------------------
def result_columns(rows: list[dict]) -> list[str]:
    keys = {k for row in rows for k in row}
    columns = [c for c in BASE_COLUMNS if c in keys or c in ("scenario", "solver", "error")]
    for prefix in DYNAMIC_PREFIXES:
        columns += sorted(
            (k for k in keys if k.startswith(prefix) and k not in columns), key=_column_order
        )
    columns += sorted(keys - set(columns))
    return columns


def _column_order(key: str):
    """Group ``gap_<level>_mean/max`` by level (``norm`` last), mean before max."""
    if key.startswith("gap_"):
        level, _, stat = key[4:].rpartition("_")
        number = int(level[1:]) if level[1:].isdigit() else 10**6
        return (number, level, stat != "mean")
    return (0, key, False)


def _cell(value):
    if isinstance(value, bool) or value is None:
        return "" if value is None else str(value).lower()
    if isinstance(value, float | np.floating):
        return "" if math.isnan(value) else f"{float(value):.9g}"
    return value


def write_csv(path: Path, rows: list[dict], columns: list[str]) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns, restval="", extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _cell(v) for k, v in row.items()})


def write_outputs(result: BenchResult, plots: bool = True) -> None:
    from . import report

    out = result.out
    rows = result.rows
    write_csv(out / "results.csv", rows, result_columns(rows))
    per_level = [p for r in result.records for p in r.per_level]
    level_columns = ["scenario", "solver", "level", "tasks", "n", "mean", "max", "min"]
    level_columns += ["meaningful", "first", "residual_mean", "ref_residual_mean"]
    write_csv(out / "optimality.csv", per_level, level_columns)
    summary = {
        "command": result.command,
        "mode": "quick" if result.quick else "full",
        "wall_s": result.wall_s,
        "executor": result.executor,
        "solvers": result.solvers,
        "skipped_backends": result.skipped_backends,
        "skipped_scenarios": result.skipped_scenarios,
        "scenarios": [sc.name for sc in result.scenarios],
        "opt_every": result.opt_every,
        "machine": result.machine_start,
        "load_average_end": result.load_end,
        "largest": result.largest,
        "breakdown": result.breakdown,
        "daqp_hierarchical": result.daqp,
        "reference_agreement": result.agreement,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=_json_default))
    report.write(result, plots=plots)


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return str(value)
