"""Solve time per method on random UVMS-sized stacks, and how it scales (docs/performance.md).

    python -m hqp.bench.stack_speed [--repeats 300] [--stacks 20] [--quick]
    python -m hqp.bench.stack_speed --missions q6 q10-small --duration 15   # whole steps

Methods, interleaved stack by stack (the machine is shared: ratios within one run are the
result, absolute numbers move with the load): the reference cascade (numpy, quadprog), the
compiled cascade (``kernel="numba"``, warm-started across repetitions as in a control loop, and
cold), the reference iCAT, the compiled iCAT, and DAQP's hierarchical mode (one C call,
:func:`hqp.bench.timing.daqp_hierarchical`). The JIT / import warm-up (building each method:
imports; its first call: numba's compile or the load of its on-disk cache) is measured first
(:func:`benchmarks.yardstick.first_call`), reported separately and never mixed into the step
times.

Stacks: :func:`uvms_like_stack` (13 variables; joint-limit bounds, inequalities drawn so that
some are active, equality tasks, a conflicting last level). Scaling (:data:`SCALING_POINTS`):
levels 1…30 at 13 variables, and 13/20/30/50 variables at 8 levels, for the cascade, iCAT and
DAQP's hierarchical mode, with the cost per extra level (least-squares slope over 1…30).
Whole steps of missions: :mod:`benchmarks.mission_speed`.
"""

from __future__ import annotations

import argparse
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

import hqp
from hqp.threads import limit_blas_threads

from .timing import daqp_hierarchical
from .yardstick import first_call

#: Scaling table points ``(levels, variables)``: levels 1…30 at 13 variables, then 20/30/50
#: variables at 8 levels (8 levels at 13 variables is in the first set).
SCALING_LEVELS = tuple(range(1, 31))
SCALING_VARIABLES = (13, 20, 30, 50)
SCALING_POINTS = [(L, 13) for L in SCALING_LEVELS] + [
    (8, n) for n in SCALING_VARIABLES if (8, n) != (8, 13)
]
#: Random stacks per scaling point.
SCALING_STACKS = 3
#: The scaling table's methods; ``--quick`` leaves out the numpy references.
SCALING_METHODS = ("cascade (numpy)", "cascade (numba, warm)", "icat (numpy)", "icat (numba)",
                   "daqp hierarchical")  # fmt: skip
REFERENCES = ("cascade (numpy)", "icat (numpy)")
YARDSTICK = "daqp hierarchical"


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


class DaqpHierarchical:
    """DAQP's hierarchical mode with a ``solve(levels)`` method (the yardstick)."""

    def __init__(self):
        import daqp  # noqa: F401  (the import is this method's warm-up)

    def solve(self, levels):
        return daqp_hierarchical(levels)


def _fast_icat():
    from hqp.icat_fast import FastICAT

    return FastICAT()


#: Method name → a factory of a fresh solver object.
FACTORIES: dict[str, Callable[[], Any]] = {
    "cascade (numpy)": lambda: hqp.CascadeQP("quadprog"),
    "cascade (numba, warm)": lambda: hqp.CascadeQP("quadprog", kernel="numba"),
    "cascade (numba, cold)": lambda: hqp.CascadeQP("quadprog", kernel="numba", warm_start=False),
    "icat (numpy)": hqp.ICAT,
    "icat (numba)": _fast_icat,
    YARDSTICK: DaqpHierarchical,
}


def warm_up(names=None) -> dict[str, dict[str, float]]:
    """Per method, ``{"build_s", "first_solve_s"}`` of a fresh object in this process (the
    first build imports, the first solve compiles or loads numba's cache); run before any
    timing so that no timed call pays them."""
    levels = uvms_like_stack(0)
    return {name: first_call(FACTORIES[name], levels) for name in names or FACTORIES}


def time_stacks(stacks, repeats: int, methods=None) -> dict[str, np.ndarray]:
    """Per-method solve times (s) over ``stacks × repeats``, methods interleaved per stack.

    ``methods``: name → solve function (default: every method of :data:`FACTORIES`)."""
    methods = methods or {name: make().solve for name, make in FACTORIES.items()}
    times: dict[str, list[float]] = {name: [] for name in methods}
    for levels in stacks:
        for name, solve in methods.items():
            solve(levels)  # warm start (a control loop sees the same structure every step)
            for _ in range(repeats):
                start = time.perf_counter()
                solve(levels)
                times[name].append(time.perf_counter() - start)
    return {k: np.array(v) for k, v in times.items()}


def stacks_table(n_stacks: int, repeats: int, levels: int = 6) -> list[dict]:
    """Per method: ``median_us``, ``p95_us`` and ``ratio`` (÷ DAQP hierarchical medians) over
    ``n_stacks`` random 13-variable stacks of ``levels`` levels."""
    stacks = [uvms_like_stack(seed, levels=levels) for seed in range(n_stacks)]
    times = time_stacks(stacks, repeats)
    yard = float(np.median(times[YARDSTICK]))
    return [
        {
            "method": name,
            "median_us": float(np.median(t)) * 1e6,
            "p95_us": float(np.percentile(t, 95)) * 1e6,
            "ratio": float(np.median(t)) / yard,
        }
        for name, t in times.items()
    ]


def scaling_table(repeats: int, quick: bool, stacks: int = SCALING_STACKS) -> dict:
    """Median solve time (µs) per method at every point of :data:`SCALING_POINTS`.

    Returns ``{"methods": [...], "rows": [{"levels", "n", "median_us": {method: µs}}],
    "per_level_us": {method: slope}}`` with the least-squares slope of the median over levels
    1…30 at 13 variables (the cost per extra level)."""
    names = [m for m in SCALING_METHODS if not (quick and m in REFERENCES)]
    rows: list[dict[str, Any]] = []
    for L, n in SCALING_POINTS:
        solvers = {name: FACTORIES[name]().solve for name in names}  # fresh warm-start state
        t = time_stacks(
            [uvms_like_stack(s, n=n, levels=L) for s in range(stacks)], repeats, solvers
        )
        rows.append(
            {"levels": L, "n": n, "median_us": {k: float(np.median(t[k])) * 1e6 for k in names}}
        )
    on_13 = [r for r in rows if r["n"] == 13]
    x = np.array([r["levels"] for r in on_13], dtype=float)
    slope = {k: float(np.polyfit(x, [r["median_us"][k] for r in on_13], 1)[0]) for k in names}
    return {"methods": names, "rows": rows, "per_level_us": slope}


def print_warm_up(warm: dict) -> None:
    print("\nJIT / import warm-up (s; before any timing, never part of the step times)\n")
    print("| method | build (imports) | first solve (JIT compile or cache load) |")
    print("|---|---:|---:|")
    for name, w in warm.items():
        print(f"| {name} | {w['build_s']:.3f} | {w['first_solve_s']:.3f} |")


def print_stacks(rows: list[dict], n_stacks: int, levels: int = 6) -> None:
    print(f"\nSolve time, {n_stacks} random 13-variable {levels}-level stacks")
    print("\n| method | median µs | p95 µs | ÷ DAQP hierarchical |\n|---|---:|---:|---:|")
    for r in rows:
        print(f"| {r['method']} | {r['median_us']:.1f} | {r['p95_us']:.1f} | {r['ratio']:.2f} |")


def print_scaling(table: dict, stacks: int = SCALING_STACKS) -> None:
    """Two tables: levels 1…30 at 13 variables, then 13/20/30/50 variables at 8 levels (the
    8-level 13-variable row is the same measurement in both)."""
    names = table["methods"]
    head = " | ".join(names) + " | cascade (numba) ÷ DAQP"
    rule = "|---:|---:|" + "---:|" * (len(names) + 1)
    parts = [
        ("levels at 13 variables", [r for r in table["rows"] if r["n"] == 13]),
        ("variables at 8 levels", [r for r in table["rows"] if r["levels"] == 8]),
    ]
    for title, rows in parts:
        print(f"\nScaling, {title} (median µs; {stacks} stacks per point)\n")
        print(f"| levels | n | {head} |\n{rule}")
        for r in rows:
            m = r["median_us"]
            ratio = m["cascade (numba, warm)"] / m[YARDSTICK]
            cells = " | ".join(f"{m[k]:.1f}" for k in names)
            print(f"| {r['levels']} | {r['n']} | {cells} | {ratio:.2f} |")
    slope = ", ".join(f"{k} {v:.1f}" for k, v in table["per_level_us"].items())
    print(f"\nCost per extra level at 13 variables (least-squares slope over 1…30, µs): {slope}")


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
        from .mission_speed import print_missions, report_missions

        print_missions(report_missions(args.missions, args.duration))
        return
    repeats = 30 if args.quick else args.repeats
    print_warm_up(warm_up())
    n_stacks = 5 if args.quick else args.stacks
    print_stacks(stacks_table(n_stacks, repeats), n_stacks)
    print_scaling(scaling_table(max(10, repeats // 10), args.quick))


if __name__ == "__main__":
    main()
