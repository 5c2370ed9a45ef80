"""The benchmark harness: every scenario × solver, metrics, optimality, timing, outputs.

:func:`run_bench` validates everything first (an unknown scenario or solver raises an
:class:`hqp.HqpError` subclass before anything runs), then for each scenario and each solver:

1. a short warm-up run (imports, caches; discarded), then the timed run with every step kept;
2. the run's metrics (:mod:`benchmarks.metrics`) and its per-level optimality gaps at every
   ``opt_every``-th step outside transitions (:mod:`benchmarks.optimality`);
3. after the scenario, the side-by-side figure of iCAT and the best cascade backend.

Then, on stacks sampled from the largest exercise hierarchy, the per-level time breakdown and
DAQP's hierarchical mode (:mod:`benchmarks.timing`), and finally ``results.csv`` (one tidy row
per scenario × solver), ``optimality.csv`` (one row per scenario × solver × level),
``summary.json`` and ``report.md`` with its figures.
"""

from __future__ import annotations

import functools
import math
import shlex
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from hqp.scenarios import spec
from hqp.scenarios.solvers import parse

from . import machine, metrics, optimality, report, results, solvers, timing
from .results import BASE_COLUMNS, BenchResult, Record, result_columns, write_csv
from .stats import best_cascade

#: Optimality sampling stride (every k-th step) in --quick and in full mode.
QUICK_OPT_EVERY = 10
FULL_OPT_EVERY = 1
#: Simulated seconds of the discarded warm-up run of each (scenario, solver).
WARMUP_S = 0.05
#: Stacks sampled from the largest exercise for the time breakdown (quick / full).
QUICK_STACKS = 60
FULL_STACKS = 300

#: Re-exported for callers of the runner: the tables' definitions live in :mod:`.results`.
__all__ = ["BASE_COLUMNS", "BenchResult", "Record", "best_cascade", "result_columns", "run_bench"]
__all__ += ["write_csv", "write_outputs"]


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


def reproduce_command(out, scenarios=None, solver_names=None, quick=False, opt_every=None,
                      duration=None, plots=True) -> str:  # fmt: skip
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
) -> BenchResult:
    """Run the benchmark and write its outputs into ``out``; see the module docstring."""
    start = time.perf_counter()
    scenario_list, broken = resolve_scenarios(scenarios)
    selection = solvers.select(solver_names)
    if duration is not None and not (duration > 0 and math.isfinite(duration)):
        raise solvers.BenchError(f"--duration must be a positive number of seconds, got {duration}")
    every = int(opt_every) if opt_every else (QUICK_OPT_EVERY if quick else FULL_OPT_EVERY)
    if every < 1:
        raise solvers.BenchError(f"--opt-every must be ≥ 1, got {opt_every}")
    n_stacks = stacks if stacks is not None else (QUICK_STACKS if quick else FULL_STACKS)
    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    command = reproduce_command(out, scenarios, solver_names, quick, opt_every, duration, plots)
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
    )

    def horizon(sc) -> float:
        if duration is not None:
            return float(duration)
        return float(sc.quick_duration if quick else sc.duration)

    total = sum(int(round(horizon(sc) / sc.dt)) * len(selection.solvers) for sc in scenario_list)
    bar = _progress_bar(total, progress, log_lines=log)
    largest = {"rows": -1, "levels": -1}
    stack_source = next((s for s in selection.solvers if solvers.is_cascade(s)), None)
    stack_source = stack_source or selection.solvers[0]
    try:
        for sc in scenario_list:
            trajs = {}
            for name in selection.solvers:
                bar.set_postfix_str(f"{sc.name} · {name}", refresh=False)
                record, traj = _run_one(sc, name, horizon(sc), quick, every, bar)
                result.records.append(record)
                if getattr(bar, "lines", False):
                    n_done = len(result.records)
                    n_all = len(scenario_list) * len(selection.solvers)
                    verdict = {True: "pass", False: "fail"}.get(record.row.get("success"))
                    status = record.row["error"] or verdict or "not judged"
                    elapsed = time.perf_counter() - start
                    print(
                        f"[{n_done}/{n_all}] {sc.name} · {name}: {status} "
                        f"({record.row['wall_s']:.1f} s, {elapsed:.0f} s total)",
                        file=sys.stderr,
                        flush=True,
                    )
                if traj is None:
                    continue
                size = (record.row["hierarchy_rows"], record.row["hierarchy_levels"])
                if name == stack_source and size > (largest["rows"], largest["levels"]):
                    largest = {
                        "scenario": sc.name,
                        "rows": size[0],
                        "levels": size[1],
                        "stacks": _sample_stacks(traj, sc, n_stacks),
                        "source": name,
                    }
                traj.steps = []  # keep the columns only (figures); free the per-step records
                trajs[name] = traj
            if plots and trajs:
                path = _comparison_figure(sc, trajs, result)
                if path is not None:
                    result.comparison_figures[sc.name] = path
            del trajs
    finally:
        bar.close()

    stacks_largest = largest.pop("stacks", [])
    result.largest = largest
    if stacks_largest:
        sc_largest = next(s for s in scenario_list if s.name == largest["scenario"])
        _, ref = solvers.reference_for("icat")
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


def _progress_bar(total: int, enabled: bool, log_lines: bool = False):
    try:
        from tqdm import tqdm
    except ImportError:  # tqdm is a dependency, but a missing bar must not stop a benchmark
        enabled = False
    if not enabled:
        bar = _NoBar()
        bar.lines = log_lines
        return bar
    return tqdm(
        total=total, unit="step", desc="hqp bench", file=sys.stderr, mininterval=0.5, smoothing=0.1
    )


class _NoBar:
    """No bar (not a terminal, or disabled): the runner prints one line per finished run."""

    lines = True

    def update(self, n=1):
        pass

    def set_postfix_str(self, *args, **kwargs):
        pass

    def close(self):
        pass


#: Trajectories (without their steps) of this process's runs, by (scenario, solver, steps):
#: the baselines of comparison criteria (q9 and q8-single-phase compare with q8).
_RUNS: dict = {}


@functools.cache
def _baseline_names() -> frozenset:
    return frozenset(c.baseline for n in spec.scenario_names() for c in spec.load(n).criteria)


def _judge(row: dict, sc, traj, solver: str) -> None:
    """Criteria with their baselines, "reached at" times, and no verdict on a shortened horizon
    (docs/fidelity.md): ``success`` and ``pass_*`` are None when the run is not judged."""
    import dataclasses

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
    row["success"] = all(r["passed"] for r in results) if judged else None
    row["criteria_passed"] = f"{sum(r['passed'] for r in results)}/{len(results)}"


def _run_one(sc, name, horizon, quick, every, bar):
    """Run one (scenario, solver); return its :class:`Record` and trajectory (None on error)."""
    from hqp.scenarios.simulator import Simulation

    base = {
        "scenario": sc.name,
        "solver": name,
        "method": parse(name).method,
        "backend": parse(name).backend or "",
        "mode": "quick" if quick else "full",
        "horizon_s": horizon,
        "error": "",
    }
    n_steps = int(round(horizon / sc.dt))
    try:
        Simulation(sc, solvers.make(name)).run(min(WARMUP_S, horizon))
    except Exception:  # the timed run reports the problem
        pass
    done = 0

    def tick(n=1):
        nonlocal done
        done += n
        bar.update(n)

    wall_start = time.perf_counter()
    try:
        sim = Simulation(sc, solvers.make(name))
        traj = sim.run(horizon, keep_steps=True, progress=tick)
    except Exception as exc:  # a failing solver is a result, not a crash
        bar.update(max(0, n_steps - done))
        row = {**base, "error": f"{type(exc).__name__}: {exc}", "success": False}
        row["failed_at_s"] = done * sc.dt  # the step that raised
        row["wall_s"] = time.perf_counter() - wall_start
        return Record(sc.name, name, row), None
    bar.update(max(0, n_steps - done))  # the mission may end before the horizon
    wall = time.perf_counter() - wall_start
    row = {**base, **metrics.run_metrics(traj, sc)}
    _judge(row, sc, traj, name)
    row["hierarchy_rows"], row["hierarchy_levels"] = metrics.hierarchy_size(traj.steps)
    bar.set_postfix_str(f"{sc.name} · {name} · optimality", refresh=False)
    references = [solver for _, solver in solvers.references_for(name)]
    opt_summary, per_level = optimality.evaluate_run(traj, sc, references, every)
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
    return record, traj


def _sample_stacks(traj, sc, n: int) -> list:
    """Up to ``n`` defining hierarchies, evenly spaced over the steps outside transitions."""
    mask = metrics.transition_mask(traj, sc)[: len(traj.steps)]
    candidates = np.flatnonzero(~mask)
    if candidates.size == 0 or n <= 0:
        return []
    pick = candidates[np.unique(np.linspace(0, candidates.size - 1, n).astype(int))]
    return [traj.steps[int(i)].levels for i in pick if traj.steps[int(i)].levels]


def _comparison_figure(sc, trajs, result):
    from hqp.scenarios.plots import plot_comparison, slug

    pair = {}
    if "icat" in trajs:
        pair["icat"] = trajs["icat"]
    best = best_cascade(result.records, sc.name)
    if best in trajs:
        pair[best] = trajs[best]
    if not pair:
        pair = dict(list(trajs.items())[:2])
    path = result.out / "figures" / f"compare_{slug(sc.name)}.png"
    try:
        return plot_comparison(pair, sc, path)
    except Exception as exc:  # a figure must never cost the numbers
        print(f"hqp bench: figure for {sc.name} failed: {exc}", file=sys.stderr)
        return None


# -- outputs --------------------------------------------------------------------------------------
def write_outputs(result: BenchResult, plots: bool = True) -> None:
    """The stored results (:func:`results.write`), then ``report.md`` rendered from them."""
    results.write(result)
    report.render_report(result.out, plots=plots)
