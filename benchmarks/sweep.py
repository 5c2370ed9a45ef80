"""``hqp sweep SCENARIO``: a Monte-Carlo campaign of one exercise (docs/scale.md).

``N`` samples (:mod:`benchmarks.sampling`: start pose, task gains, disturbance, altitude noise,
seafloor offset, drawn from a seed), each run with every solver, locally (``--jobs``) or on a
Dask cluster (``--scheduler``). Each finished run appends one row to ``OUT/rows.jsonl``
(:mod:`benchmarks.sweep_store`), so ``--resume`` continues an interrupted campaign where it
stopped (or extends it to a larger ``N``: the first samples stay the same). At the end
:func:`benchmarks.sweep_report.render_sweep` writes the tidy table, the success rates with
their Wilson intervals, the distribution figures and ``report.md``.

A run is the scenario's mission with the sample's variations, judged by the scenario's own
criteria (:func:`benchmarks.metrics.run_metrics`): success, every criterion, margins, time to
goal. The optimality re-solves of ``hqp bench`` are not made (they would triple the cost and
say nothing about robustness).
"""

from __future__ import annotations

import math
import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from hqp.scenarios import spec

from . import machine, metrics, parallel, sampling, solvers, sweep_store
from .progress import progress_bar
from .runner import check_out_dir

#: Solvers of a sweep unless ``--solvers`` says otherwise: the two methods, each once.
DEFAULT_SOLVERS = ("icat", "cascade:quadprog")
DEFAULT_SAMPLES = 100
DEFAULT_SEED = 0


@dataclass
class SampleTask:
    """One run: sample ``index`` of the campaign with ``solver`` (picklable, self-contained)."""

    scenario: spec.Scenario  # as loaded (the variations apply in the run)
    variations: sampling.Variations
    seed: int
    index: int
    solver: str
    horizon: float


def run_sample(task: SampleTask) -> dict:
    """The tidy row of one run (an exception of the solver is a failed row, not a crash)."""
    with parallel.single_threaded_blas():
        sim = sampling.SweepSimulation(
            task.scenario, solvers.make(task.solver), task.variations, task.seed, task.index
        )
        row = {"sample": task.index, "solver": task.solver, "scenario": task.scenario.name}
        row.update(error="", **sim.sample_columns())
        start = time.perf_counter()
        try:
            traj = sim.run(task.horizon)
        except Exception as exc:  # a failing solver is a result
            row.update(error=f"{type(exc).__name__}: {exc}", success=False)
        else:
            row.update(metrics.run_metrics(traj, sim.scenario))
        row["wall_s"] = time.perf_counter() - start
    return row


def _count(value, name: str, default: int, minimum: int) -> int:
    value = default if value is None else value
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise solvers.BenchError(f"{name} must be a whole number ≥ {minimum}, got {value!r}")
    return value


def campaign(
    scenario, samples=None, seed=None, vary=(), solver_names=None, quick=False, duration=None
) -> dict:
    """Validate everything a campaign needs; return its manifest (what it is, reproducibly)."""
    sc = spec.load(scenario)
    section, _ = sampling.merge(sc.sweep, list(vary))
    variations = sampling.parse(section, sc.path.name)
    n = _count(
        samples if samples is not None else section.get("samples"),
        "--samples (N)",
        DEFAULT_SAMPLES,
        1,
    )
    s = _count(seed if seed is not None else section.get("seed"), "--seed", DEFAULT_SEED, 0)
    names = solvers.select(solver_names or list(DEFAULT_SOLVERS)).solvers
    if duration is not None and not (duration > 0 and math.isfinite(duration)):
        raise solvers.BenchError(f"--duration must be a positive number of seconds, got {duration}")
    horizon = float(
        duration if duration is not None else (sc.quick_duration if quick else sc.duration)
    )
    return {
        "kind": "sweep",
        "scenario": sc.name,
        "scenario_path": str(sc.path),
        "variations": variations.as_dict(),
        "vary": list(vary),
        "seed": s,
        "samples": n,
        "solvers": names,
        "horizon_s": horizon,
        "quick": bool(quick),
    }


def run_sweep(
    scenario,
    out,
    samples=None,
    seed=None,
    vary=(),
    solver_names=None,
    quick=False,
    duration=None,
    jobs=1,
    scheduler=None,
    resume=False,
    progress=True,
    log=False,
    plots=True,
) -> list[dict]:
    """Run (or continue) the campaign into ``out``; returns the success summary per solver."""
    from .sweep_report import render_sweep

    manifest = campaign(scenario, samples, seed, vary, solver_names, quick, duration)
    jobs = parallel.validate_jobs(jobs)
    out = check_out_dir(out)
    manifest["command"] = _command(scenario, out, manifest, vary, solver_names, quick, duration)
    old = sweep_store.read_manifest(out)
    done = _previous(out, old, manifest, resume)
    executor = parallel.make_executor(jobs, scheduler)
    manifest["sessions"] = (old or {}).get("sessions", []) if resume else []
    session = {
        "executor": executor.description,
        "load_start": machine.load_average(),
        "started": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
    }
    sweep_store.write_manifest(out, manifest)
    sc, tasks = _pending(manifest, done)
    total = manifest["samples"] * len(manifest["solvers"])
    finished_now = [0]
    start = time.perf_counter()
    try:
        _execute(out, executor, tasks, total, f"hqp sweep {sc.name}", (progress, log), finished_now)
    finally:
        session.update(
            runs=finished_now[0],  # finished in this session
            wall_s=time.perf_counter() - start,
            load_end=machine.load_average(),
        )
        manifest["sessions"].append(session)
        sweep_store.write_manifest(out, manifest)
    return render_sweep(out, plots=plots)


def _pending(manifest: dict, done: set):
    """The campaign's scenario and its (sample, solver) runs not yet stored."""
    sc = spec.load(manifest["scenario_path"])
    variations = sampling.Variations(**manifest["variations"])
    tasks = [
        SampleTask(sc, variations, manifest["seed"], i, name, manifest["horizon_s"])
        for i in range(manifest["samples"])
        for name in manifest["solvers"]
        if (i, name) not in done
    ]
    return sc, tasks


def _execute(out: Path, executor, tasks, total: int, label: str, display, counter: list) -> None:
    """Run ``tasks`` on ``executor``, appending each row to the store as it arrives (a progress
    bar, or one line per run with ``log``); ``counter[0]`` counts the runs finished so far."""
    progress, log = display
    bar = progress_bar(total, progress, label, "run", log)
    bar.update(total - len(tasks))
    writer = sweep_store.RowWriter(out)

    def finished(_: int, row: dict) -> None:
        writer.write(row)
        bar.update(1)
        counter[0] += 1
        if getattr(bar, "lines", False):
            status = row["error"] or ("pass" if row.get("success") else "fail")
            print(
                f"[{total - len(tasks) + counter[0]}/{total}] sample {row['sample']} · "
                f"{row['solver']}: {status}",
                file=sys.stderr,
                flush=True,
            )

    try:
        parallel.run_ordered(executor, run_sample, tasks, finished)
    finally:
        bar.close()
        writer.close()
        executor.close()


def _previous(out: Path, old: dict | None, manifest: dict, resume: bool) -> set:
    """The (sample, solver) runs already stored, after checking they belong to this campaign."""
    if old is None:
        if (out / sweep_store.ROWS).exists():
            raise solvers.BenchError(
                f"{out}: holds {sweep_store.ROWS} but no {sweep_store.MANIFEST}"
            )
        return set()
    if not resume:
        raise solvers.BenchError(
            f"{out} already holds a campaign of {old.get('scenario')} "
            f"({len(sweep_store.read_rows(out))} runs stored): add --resume to continue it, "
            "or choose another --out"
        )
    for key in ("scenario", "variations", "seed", "solvers", "horizon_s"):
        if old.get(key) != manifest[key]:
            raise solvers.BenchError(
                f"--resume: {out} holds a campaign with {key} = {old.get(key)!r}, this one has "
                f"{manifest[key]!r}; same options (only --samples may grow) or another --out"
            )
    return {(r["sample"], r["solver"]) for r in sweep_store.read_rows(out)}


def _command(scenario, out, manifest, vary, solver_names, quick, duration) -> str:
    parts = [
        "hqp",
        "sweep",
        str(scenario),
        "--samples",
        str(manifest["samples"]),
        "--seed",
        str(manifest["seed"]),
    ]
    for v in vary:
        parts += ["--vary", v]
    if solver_names:
        parts += ["--solvers", *solver_names]
    if quick:
        parts.append("--quick")
    if duration is not None:
        parts += ["--duration", f"{duration:g}"]
    return shlex.join([*parts, "--out", str(out)])
