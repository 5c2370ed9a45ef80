"""``report.md``'s per-exercise speed table: step and solve, warm-up, DAQP ratio (issue #9).

One row per (exercise, solver) of a benchmark's stored results (``results.csv``):

* *step* and *solve* — median / p95 over every step of the timed run (µs; ``step_*_us``,
  ``solve_*_us``), the warm-up run excluded;
* *warm-up* — the discarded warm-up run's first solve (``warmup_first_solve_s``: numba's JIT
  compile or the load of its on-disk cache on the first call in a worker process, a cold solve
  afterwards) and the building of the solver (``warmup_build_s``: imports), in ms;
* *vs DAQP* — the solver and DAQP's hierarchical mode on the same stacks sampled from the run
  (:func:`benchmarks.yardstick.daqp_ratio`): both medians in µs and their ratio.

``python -m hqp.bench.speed_table DIR [--by-exercise]`` prints the table of a benchmark folder
(``--by-exercise``: one row per exercise, the solvers side by side, as in the README).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from .format import fmt, num, table

#: The table's columns: header, then the ``results.csv`` keys of each cell.
HEADER = [
    "exercise",
    "solver",
    "step median / p95 (µs)",
    "solve median / p95 (µs)",
    "warm-up: first solve / build (ms)",
    "on sampled stacks: solver / DAQP hier. (µs)",
    "÷ DAQP hier.",
]


def _pair(row: dict, a: str, b: str, scale: float = 1.0, kind: str = "us") -> str:
    return f"{fmt(num(row, a) * scale, kind)} / {fmt(num(row, b) * scale, kind)}"


def speed_rows(rows: list[dict]) -> list[list[str]]:
    """The table's cells, one list per (exercise, solver) row of ``results.csv``."""
    body = []
    for r in rows:
        stacks = r.get("daqp_stacks")
        value = num(r, "daqp_ratio")
        ratio = f"{value:.2f}×" if math.isfinite(value) else "–"
        body.append(
            [
                str(r["scenario"]),
                f"`{r['solver']}`",
                _pair(r, "step_median_us", "step_p95_us"),
                _pair(r, "solve_median_us", "solve_p95_us"),
                _pair(r, "warmup_first_solve_s", "warmup_build_s", 1e3, "g"),
                _pair(r, "daqp_solve_median_us", "daqp_median_us")
                + (f" ({stacks} stacks)" if stacks else ""),
                ratio,
            ]
        )
    return body


def exercise_table(rows: list[dict], solvers: list[str]) -> str:
    """One row per exercise, per solver its step and solve median / p95 and ÷ DAQP (µs)."""
    by_key = {(str(r["scenario"]), str(r["solver"])): r for r in rows}
    exercises = list(dict.fromkeys(str(r["scenario"]) for r in rows))
    header = ["exercise"]
    for s in solvers:
        header += [f"`{s}` step", "solve", "÷ DAQP"]
    body = []
    for name in exercises:
        cells = [name]
        for s in solvers:
            r = by_key.get((name, s), {})
            value = num(r, "daqp_ratio")
            cells += [
                _pair(r, "step_median_us", "step_p95_us"),
                _pair(r, "solve_median_us", "solve_p95_us"),
                f"{value:.2f}×" if math.isfinite(value) else "–",
            ]
        body.append(cells)
    return table(header, body, "l" + "r" * (len(header) - 1))


def ratio_summary(rows: list[dict]) -> str:
    """Per solver, the median over exercises of the ratio to DAQP hierarchical and its range."""
    by_solver: dict[str, list[float]] = {}
    for r in rows:
        v = num(r, "daqp_ratio")
        if math.isfinite(v):
            by_solver.setdefault(str(r["solver"]), []).append(v)
    if not by_solver:
        return "No run was timed against DAQP's hierarchical mode (daqp not installed?)."
    parts = [
        f"`{s}` {np.median(v):.2f}× ({min(v):.2f}–{max(v):.2f}×, {len(v)} exercises)"
        for s, v in by_solver.items()
    ]
    return (
        "Solve ÷ DAQP hierarchical on the same stacks, median over exercises: "
        + "; ".join(parts)
        + "."
    )


def warmup_summary(rows: list[dict]) -> str:
    """Per solver, the largest first solve (the JIT compile or cache load of a fresh process)."""
    by_solver: dict[str, list[float]] = {}
    for r in rows:
        v = num(r, "warmup_first_solve_s") + num(r, "warmup_build_s")
        if math.isfinite(v):
            by_solver.setdefault(str(r["solver"]), []).append(v)
    if not by_solver:
        return ""
    parts = [f"`{s}` {max(v):.2f} s" for s, v in by_solver.items()]
    return (
        "JIT / import warm-up (largest build + first solve of a run, i.e. the first run of a "
        "worker process: the imports, numba's compile or the load of its on-disk cache; the "
        "`cascade:*` solvers share one kernel, so only the first of them in a process pays "
        "it): " + "; ".join(parts) + ". It is reported apart: the timed runs start after the "
        "warm-up run."
    )


def speed_section(result) -> str:
    """The ``## Speed per exercise`` section of ``report.md``."""
    rows = [r.row for r in result.records]
    if not rows:
        return "No runs.\n"
    text = [
        "Per exercise and solver (definitions in `benchmarks/speed_table.py` and "
        "docs/benchmark.md): *step* = kinematics + task assembly + solve over every step of "
        "the timed run; *solve* = the solver's calls; *warm-up* = the discarded run before it; "
        "*on sampled stacks* = the solver and DAQP's hierarchical mode, alternately, on the "
        "same defining hierarchies sampled from the run (fastest of "
        "3 repetitions per stack, median over the stacks).",
        "",
        table(HEADER, speed_rows(rows), "ll" + "r" * (len(HEADER) - 2)),
        "",
        ratio_summary(rows),
    ]
    warm = warmup_summary(rows)
    if warm:
        text += ["", warm]
    return "\n".join(text) + "\n"


def main(argv=None) -> None:
    from . import results

    parser = argparse.ArgumentParser(description="print a benchmark folder's speed table")
    parser.add_argument("folder", help="an `hqp bench --out` folder")
    parser.add_argument("--solvers", nargs="*", help="only these solvers")
    parser.add_argument(
        "--by-exercise", action="store_true", help="one row per exercise, solvers side by side"
    )
    args = parser.parse_args(argv)
    rows = results.read_csv(results.Path(args.folder) / "results.csv")
    if args.solvers:
        rows = [r for r in rows if r["solver"] in args.solvers]
    if args.by_exercise:
        solvers = args.solvers or list(dict.fromkeys(str(r["solver"]) for r in rows))
        print(exercise_table(rows, solvers))
    else:
        print(table(HEADER, speed_rows(rows), "ll" + "r" * (len(HEADER) - 2)))
    print()
    print(ratio_summary(rows))
    warm = warmup_summary(rows)
    if warm:
        print()
        print(warm)


if __name__ == "__main__":
    main()
