"""Solve time of a 13-variable, 9-level UVMS-sized stack, per solver (median of many solves).

    python -m hqp.bench.stack_speed [--repeats 2000]

The stack mixes what a UVMS hierarchy holds: joint-limit bounds (7 rows), an attitude
inequality, an altitude inequality, a 6-row tool equality, a 3-row vehicle equality, a
manipulability inequality, a 4-row arm-shape equality, a 6-row velocity equality and a
conflicting 2-row equality; inequality bounds are drawn so that some are active.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

import hqp


def uvms_like_stack(seed: int = 0, n: int = 13) -> list[list[hqp.Task]]:
    rng = np.random.default_rng(seed)

    def rows(m):
        return rng.normal(size=(m, n))

    joint = np.eye(n)[:7]
    return [
        [hqp.Inequality(joint, -0.05 * np.ones(7), 0.05 * np.ones(7), name="joint limits")],
        [hqp.Inequality(rows(1), upper=[-0.1], name="attitude")],
        [hqp.Inequality(rows(1), lower=[0.2], name="altitude")],
        [hqp.Equality(rows(6), rng.normal(size=6), name="tool")],
        [hqp.Equality(rows(3), rng.normal(size=3), name="vehicle")],
        [hqp.Inequality(rows(1), lower=[0.5], name="manipulability")],
        [hqp.Equality(rows(4), rng.normal(size=4), name="shape")],
        [hqp.Equality(rows(6), rng.normal(size=6), name="velocity")],
        [hqp.Equality(rows(2), rng.normal(size=2), name="extra")],
    ]


def median_solve_time(solver, levels, repeats: int) -> tuple[float, float, int]:
    solver.solve(levels)  # warm-up
    times = np.empty(repeats)
    for i in range(repeats):
        start = time.perf_counter()
        sol = solver.solve(levels)
        times[i] = time.perf_counter() - start
    return float(np.median(times)), float(np.percentile(times, 95)), sol.qp_calls


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2000)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    levels = uvms_like_stack()
    solvers = [hqp.ICAT()] + [hqp.CascadeQP(b) for b in hqp.available_backends()]
    print(f"{'solver':<26} {'median µs':>10} {'p95 µs':>10} {'QPs/solve':>10}")
    for solver in solvers:
        med, p95, qps = median_solve_time(solver, levels, args.repeats)
        print(f"{solver!r:<26} {med * 1e6:>10.1f} {p95 * 1e6:>10.1f} {qps:>10}")


if __name__ == "__main__":
    main()
