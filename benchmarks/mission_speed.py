"""Whole control steps of missions, reference and fast solvers side by side (docs/performance.md).

    python -m hqp.bench.stack_speed --missions q6 q10-small --duration 15

Per mission and solver (``cascade-ref``, ``cascade``, ``icat-ref``, ``icat``, alternated
``repeats`` times in one process, so every solver sees the same load):

* the warm-up first (:func:`benchmarks.pairs.warm_up`: building the solver, its first solve —
  numba's compile or cache load —, the whole warm-up run), reported apart; the timed runs
  start after it;
* median / p95 over every step of the timed runs of the simulator's own columns: kinematics,
  task assembly, solve and the whole step (kinematics + tasks + solves), and the whole step ÷
  that of the solver's numpy reference;
* the solver against DAQP's hierarchical mode on ``daqp_stacks`` defining hierarchies sampled
  from its last run (:func:`benchmarks.pairs.daqp_columns`).
"""

from __future__ import annotations

import numpy as np

#: The solvers compared, each fast path after its reference.
SOLVERS = ("cascade-ref", "cascade", "icat-ref", "icat")
#: The simulator's per-step time columns (s), in table order.
PARTS = ("kinematics_time", "task_time", "solve_time", "step_time")
#: Stacks sampled from each run for the DAQP ratio.
DAQP_STACKS = 30


def _one(scenario, solver: str, runs: list[dict], daqp: dict, warm: dict) -> dict:
    cols = {k: np.concatenate([r[k] for r in runs]) for k in PARTS}
    return {
        "mission": scenario.name,
        "solver": solver,
        "steps": int(cols["step_time"].size),
        "median_us": {k: float(np.median(cols[k])) * 1e6 for k in PARTS},
        "p95_us": {k: float(np.percentile(cols[k], 95)) * 1e6 for k in PARTS},
        **warm,
        **daqp,
    }


def report_missions(names, duration: float | None, repeats: int = 2,
                    daqp_stacks: int = DAQP_STACKS) -> list[dict]:  # fmt: skip
    """One dict per (mission, solver): ``median_us`` / ``p95_us`` per part of :data:`PARTS`,
    ``step_ratio`` (whole step ÷ the reference's), the ``warmup_*`` and ``daqp_*`` values."""
    from hqp.scenarios import spec
    from hqp.scenarios.simulator import Simulation

    from . import solvers
    from .pairs import daqp_columns, sample_stacks, warm_up

    out = []
    for mission in names:
        scenario = spec.load(mission)
        horizon = float(duration if duration is not None else scenario.duration)
        warm = {s: warm_up(scenario, s, horizon) for s in SOLVERS}
        runs: dict[str, list] = {s: [] for s in SOLVERS}
        stacks: dict[str, list] = {}
        for i in range(repeats):
            for s in SOLVERS:
                last = i == repeats - 1
                traj = Simulation(scenario, solvers.make(s)).run(duration, keep_steps=last)
                runs[s].append({k: np.asarray(traj.columns[k], dtype=float) for k in PARTS})
                if last:
                    stacks[s] = sample_stacks(traj, scenario, daqp_stacks)
        rows = {s: _one(scenario, s, runs[s], daqp_columns(s, stacks[s]), warm[s]) for s in SOLVERS}
        for s, row in rows.items():
            ref = rows[s.removesuffix("-ref") + "-ref"]["median_us"]["step_time"]
            row["step_ratio"] = row["median_us"]["step_time"] / ref
            out.append(row)
    return out


def print_missions(rows: list[dict]) -> None:
    print("\nWhole steps, median/p95 µs over every step of the timed runs")
    print(
        "\n| mission | solver | steps | kinematics | tasks | solve | whole step | step ÷ reference "
        "| warm-up: first solve / build (ms) | solve / DAQP hier. on sampled stacks (µs) "
        "| ÷ DAQP hier. |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        cells = " | ".join(f"{r['median_us'][k]:.0f}/{r['p95_us'][k]:.0f}" for k in PARTS)
        warm = f"{r['warmup_first_solve_s'] * 1e3:.1f} / {r['warmup_build_s'] * 1e3:.1f}"
        daqp = (
            f"{r['daqp_solve_median_us']:.0f} / {r['daqp_median_us']:.0f} | {r['daqp_ratio']:.2f}"
            if "daqp_ratio" in r
            else "– | –"
        )
        head = f"| {r['mission']} | `{r['solver']}` | {r['steps']} | {cells}"
        print(f"{head} | {r['step_ratio']:.2f} | {warm} | {daqp} |")
