"""Fuzz benchmark: random hierarchies of every class against an independent reference.

    python -m hqp.bench.fuzz --cases 10000               # every installed preferred backend
    python -m hqp.bench.fuzz --cases 2000 --backends osqp quadprog --seed 1

Cases are drawn round-robin from the classes of ``tests/fuzz_cases.py`` (issue #8, item 3);
each is solved by the strict lexicographic reference of ``tests/lexref.py`` (which shares no
code with hqp and certifies every level by its KKT conditions) and by ``hqp.CascadeQP`` on
each backend. Per backend and class it prints: cases whose reference certified itself, *exact*
(every level's ‖w_k‖² within 1e-8 relative or 1e-10 absolute), *wrong* (some level beyond),
*raised* (any exception), *fallback* (``Solution.fallbacks`` not empty) and the median solve
time. Cases whose reference did not certify itself are counted apart and judge nothing.
The reference and the generators live in ``tests/`` (a development tool: run from a checkout).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from collections import defaultdict
from pathlib import Path

import hqp
from hqp.backends import PREFERRED_BACKENDS

TESTS = Path(__file__).resolve().parents[1] / "tests"


def _load():
    if str(TESTS) not in sys.path:
        sys.path.insert(0, str(TESTS))
    import fuzz_cases  # type: ignore[import-not-found]  # tests/, on sys.path above
    import lexref  # type: ignore[import-not-found]

    return fuzz_cases, lexref


def run(n_cases: int, backends: list[str], seed: int, classes: list[str]) -> dict:
    F, lexref = _load()
    stats: dict = defaultdict(lambda: defaultdict(int))
    times: dict = defaultdict(list)
    uncertified: dict = defaultdict(int)
    solvers = {b: hqp.CascadeQP(b) for b in backends}
    for i in range(n_cases):
        name = classes[i % len(classes)]
        levels = F.case(name, seed * 1_000_003 + i // len(classes))
        n = F.n_vars(levels)
        ref = lexref.solve(F.to_bounds(levels, n))
        if not ref.certified:
            uncertified[name] += 1
            continue
        tasks = F.to_hqp(levels)
        for b, solver in solvers.items():
            cell = stats[(b, name)]
            cell["cases"] += 1
            t0 = time.perf_counter()
            try:
                sol = solver.solve(tasks)
            except Exception:  # noqa: BLE001 - counting every failure is the point
                cell["raised"] += 1
                continue
            times[(b, name)].append(time.perf_counter() - t0)
            wrong = F.first_wrong_level(sol.residuals, ref.residuals) is not None
            cell["wrong" if wrong else "exact"] += 1
            cell["fallback"] += bool(getattr(sol, "fallbacks", {}))
    return {"stats": stats, "times": times, "uncertified": uncertified}


def table(result: dict, backends: list[str], classes: list[str]) -> str:
    head = "| backend | class | cases | exact | wrong | raised | fallback | median ms |"
    lines = [head, "|---|---|---:|---:|---:|---:|---:|---:|"]
    for b in backends:
        total: dict = defaultdict(int)
        all_times: list[float] = []
        for name in classes:
            cell, ts = result["stats"][(b, name)], result["times"][(b, name)]
            for key in ("cases", "exact", "wrong", "raised", "fallback"):
                total[key] += cell[key]
            all_times += ts
            lines.append(_row(b, name, cell, ts))
        lines.append(_row(f"**{b}**", "**all**", total, all_times))
    skipped = sum(result["uncertified"].values())
    lines.append(f"\nReference not certified (cases not judged): {skipped}")
    return "\n".join(lines)


def _row(b, name, cell, ts) -> str:
    med = f"{1e3 * statistics.median(ts):.2f}" if ts else "–"
    return (
        f"| {b} | {name} | {cell['cases']} | {cell['exact']} | {cell['wrong']} | "
        f"{cell['raised']} | {cell['fallback']} | {med} |"
    )


def main(argv: list[str] | None = None) -> None:
    F, _ = _load()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--backends", nargs="*", default=None)
    parser.add_argument("--classes", nargs="*", default=None, choices=list(F.CLASSES))
    args = parser.parse_args(argv)
    installed = hqp.available_backends()
    backends = args.backends or [b for b in PREFERRED_BACKENDS if b in installed]
    classes = args.classes or list(F.CLASSES)
    warnings.simplefilter("ignore")
    t0 = time.perf_counter()
    result = run(args.cases, backends, args.seed, classes)
    print(table(result, backends, classes))
    print(f"{args.cases} cases, seed {args.seed}, {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
