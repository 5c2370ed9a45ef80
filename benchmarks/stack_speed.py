"""Solve time per method on random UVMS-sized stacks, and how it scales (docs/performance.md).

    python -m hqp.bench.stack_speed [--repeats 300] [--stacks 20] [--quick]
    python -m hqp.bench.stack_speed --missions q6 q10-small --duration 15   # whole steps

Methods, interleaved stack by stack (the machine is shared: ratios within one run are the
result, absolute numbers move with the load): the reference cascade (numpy, quadprog), the
compiled cascade (``kernel="numba"``, warm-started across repetitions as in a control loop, and
cold), the reference iCAT, the compiled iCAT, and DAQP's hierarchical mode (one C call,
:func:`hqp.bench.timing.daqp_hierarchical`). The JIT warm-up (first call: compile or load the
on-disk cache) is reported separately and never mixed into the step times.

Stacks: :func:`uvms_like_stack` (13 variables; joint-limit bounds, inequalities drawn so that
some are active, equality tasks, a conflicting last level). Scaling: levels 1…30 at 13
variables, and 13/20/30/50 variables at 8 levels.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

import hqp
from hqp.icat_fast import FastICAT
from hqp.threads import limit_blas_threads

from .timing import daqp_hierarchical


def uvms_like_stack(seed: int = 0, n: int = 13, levels: int = 9) -> list[list[hqp.Task]]:
    """A 13-variable stack with a UVMS hierarchy's shape (``levels`` ≤ 9 of its levels, or more:
    extra levels repeat the pattern with fresh rows)."""
    rng = np.random.default_rng(seed)

    def rows(m):
        return rng.normal(size=(m, n))

    joint = np.eye(n)[: min(7, n)]
    pattern = [
        lambda: hqp.Inequality(rows(1), upper=[-0.1], name="attitude"),
        lambda: hqp.Inequality(rows(1), lower=[0.2], name="altitude"),
        lambda: hqp.Equality(rows(6), rng.normal(size=6), name="tool"),
        lambda: hqp.Equality(rows(3), rng.normal(size=3), name="vehicle"),
        lambda: hqp.Inequality(rows(1), lower=[0.5], name="manipulability"),
        lambda: hqp.Equality(rows(4), rng.normal(size=4), name="shape"),
        lambda: hqp.Equality(rows(6), rng.normal(size=6), name="velocity"),
        lambda: hqp.Equality(rows(2), rng.normal(size=2), name="extra"),
    ]
    out: list[list[hqp.Task]] = [
        [hqp.Inequality(joint, -0.05 * np.ones(len(joint)), 0.05 * np.ones(len(joint)), "joint")]
    ]
    while len(out) < levels:
        out.append([pattern[(len(out) - 1) % len(pattern)]()])
    return out[:levels]


def _methods():
    return {
        "cascade (numpy)": hqp.CascadeQP("quadprog").solve,
        "cascade (numba, warm)": hqp.CascadeQP("quadprog", kernel="numba").solve,
        "cascade (numba, cold)": hqp.CascadeQP("quadprog", kernel="numba", warm_start=False).solve,
        "icat (numpy)": hqp.ICAT().solve,
        "icat (numba)": FastICAT().solve,
        "daqp hierarchical": daqp_hierarchical,
    }


def warm_up() -> dict[str, float]:
    """Seconds of each method's first call (JIT compile or on-disk cache load)."""
    out = {}
    levels = uvms_like_stack(0)
    for name, solve in _methods().items():
        start = time.perf_counter()
        solve(levels)
        out[name] = time.perf_counter() - start
    return out


def time_stacks(stacks, repeats: int, methods=None) -> dict[str, np.ndarray]:
    """Per-method solve times (s) over ``stacks × repeats``, methods interleaved per stack."""
    methods = methods or _methods()
    times: dict[str, list[float]] = {name: [] for name in methods}
    for levels in stacks:
        for name, solve in methods.items():
            solve(levels)  # warm start (a control loop sees the same structure every step)
            for _ in range(repeats):
                start = time.perf_counter()
                solve(levels)
                times[name].append(time.perf_counter() - start)
    return {k: np.array(v) for k, v in times.items()}


def _row(label, t, yard):
    med, p95 = np.median(t) * 1e6, np.percentile(t, 95) * 1e6
    return f"| {label} | {med:.1f} | {p95:.1f} | {np.median(t) / np.median(yard):.2f} |"


def report_stacks(n_stacks: int, repeats: int) -> None:
    stacks = [uvms_like_stack(seed, levels=6) for seed in range(n_stacks)]
    times = time_stacks(stacks, repeats)
    print(f"\nSolve time, {n_stacks} random 13-variable 6-level stacks")
    print("\n| method | median µs | p95 µs | ÷ DAQP hierarchical |\n|---|---:|---:|---:|")
    for name, t in times.items():
        print(_row(name, t, times["daqp hierarchical"]))


def report_scaling(repeats: int, quick: bool) -> None:
    names = ["cascade (numpy)", "cascade (numba, warm)", "icat (numba)", "daqp hierarchical"]
    if quick:
        names.remove("cascade (numpy)")
    all_methods = _methods()
    methods = {k: all_methods[k] for k in names}
    print("\nScaling (median µs; 3 stacks per point)\n")
    print("| levels | n | " + " | ".join(names) + " |\n|---:|---:|" + "---:|" * len(names))
    points = [(L, 13) for L in (1, 2, 4, 6, 8, 12, 16, 20, 25, 30)]
    points += [(8, n) for n in (20, 30, 50)]
    for L, n in points:
        stacks = [uvms_like_stack(seed, n=n, levels=L) for seed in range(3)]
        t = time_stacks(stacks, repeats, methods)
        cells = " | ".join(f"{np.median(t[k]) * 1e6:.1f}" for k in names)
        print(f"| {L} | {n} | {cells} |")


def report_missions(names: list[str], duration: float | None, repeats: int = 2) -> None:
    """Whole-step times (kinematics + tasks + solves, the simulator's own columns) of missions,
    reference and fast solvers alternated ``repeats`` times in this process."""
    from hqp.scenarios import spec
    from hqp.scenarios.simulator import Simulation, make_solver

    solvers = ("cascade-ref", "cascade", "icat-ref", "icat")
    parts = ("kinematics_time", "task_time", "solve_time", "step_time")
    print("\n| mission | solver | kinematics | tasks | solve | whole step | step ÷ reference |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for mission in names:
        scenario = spec.load(mission)
        runs: dict[str, list] = {s: [] for s in solvers}
        for _ in range(repeats):
            for solver in solvers:
                columns = Simulation(scenario, make_solver(solver)).run(duration=duration).columns
                runs[solver].append({k: columns[k] * 1e6 for k in parts})
        med = {}
        for solver in solvers:
            cols = {k: np.concatenate([r[k] for r in runs[solver]]) for k in parts}
            med[solver] = float(np.median(cols["step_time"]))
            ref = med[solver.removesuffix("-ref") + "-ref"]
            cells = " | ".join(
                f"{np.median(cols[k]):.0f}/{np.percentile(cols[k], 95):.0f}" for k in parts
            )
            print(f"| {mission} | `{solver}` | {cells} | {med[solver] / ref:.2f} |")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=300)
    parser.add_argument("--stacks", type=int, default=20)
    parser.add_argument("--quick", action="store_true", help="fewer repeats, no scaling of numpy")
    parser.add_argument("--missions", nargs="*", help="time whole steps of these missions")
    parser.add_argument("--duration", type=float, help="mission seconds (default: the whole)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    limit_blas_threads()
    if args.missions:
        report_missions(args.missions, args.duration)
        return
    repeats = 30 if args.quick else args.repeats
    print(
        "JIT / first-call warm-up (s): " + ", ".join(f"{k} {v:.2f}" for k, v in warm_up().items())
    )
    report_stacks(5 if args.quick else args.stacks, repeats)
    report_scaling(max(10, repeats // 10), args.quick)


if __name__ == "__main__":
    main()
