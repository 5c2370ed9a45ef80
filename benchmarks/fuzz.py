"""Fuzz benchmark: random hierarchies of every class against an independent reference.

    python -m hqp.bench.fuzz --cases 10000 --out fuzz.csv   # every installed preferred backend
    python -m hqp.bench.fuzz --cases 2000 --backends osqp quadprog --seed 1
    python -m hqp.bench.fuzz --table fuzz.csv               # the table of a (partial) run

Cases are drawn round-robin from the classes of ``tests/fuzz_cases.py`` (issue #8, item 3);
each is solved by the strict lexicographic reference of ``tests/lexref.py`` (which shares no
code with hqp and certifies every level by its KKT conditions) and by ``hqp.CascadeQP`` on
each backend, plus the compiled kernel (``numba``: ``kernel="numba"`` on quadprog, with its
reference fallback). Per backend and class it prints: cases whose reference certified itself,
*exact* (every level's ‖w_k‖² within 1e-8 relative or 1e-10 absolute), *wrong* (some level
beyond), *raised* (any exception), *fallback* (``Solution.fallbacks`` not empty) and the median
solve time. Cases whose reference did not certify itself are counted apart and judge nothing.
``--out`` writes one CSV row per case and solver as the run goes, so a run stopped early still
gives its table (``--table``).

The reference and the generators live in ``tests/``, on purpose outside the package (the
reference must stay independent of the solver): this is a **checkout tool**. From an installed
package it looks for ``tests/`` in the source checkout, then in ``$HQP_FUZZ_TESTS``, and
otherwise stops with a message saying so.
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import sys
import time
import warnings
from collections import defaultdict
from pathlib import Path

import hqp
from hqp.backends import PREFERRED_BACKENDS

TESTS = Path(__file__).resolve().parents[1] / "tests"
#: The pseudo-backend of the compiled kernel (``CascadeQP("quadprog", kernel="numba")``).
KERNEL = "numba"
FIELDS = ("class", "seed", "solver", "outcome", "first_wrong", "fallback", "ms")


class NoCheckout(SystemExit):
    """The reference and generators of ``tests/`` are not available."""


def tests_dir() -> Path:
    """The ``tests/`` folder holding ``fuzz_cases.py`` and ``lexref.py``, or :class:`NoCheckout`."""
    for where in (os.environ.get("HQP_FUZZ_TESTS"), TESTS):
        if where and (Path(where) / "lexref.py").is_file():
            return Path(where)
    raise NoCheckout(
        "hqp.bench.fuzz needs the independent reference and the case generators of the hqp "
        f"source checkout (tests/lexref.py, tests/fuzz_cases.py); not found at {TESTS}. Run it "
        "from a checkout (pip install -e .) or set HQP_FUZZ_TESTS to the checkout's tests/ folder."
    )


def _load():
    where = str(tests_dir())
    if where not in sys.path:
        sys.path.insert(0, where)
    import fuzz_cases  # type: ignore[import-not-found]  # tests/, on sys.path above
    import lexref  # type: ignore[import-not-found]

    return fuzz_cases, lexref


def _solvers(backends: list[str]) -> dict:
    solvers = {b: hqp.CascadeQP(b) for b in backends if b != KERNEL}
    if KERNEL in backends:
        solvers[KERNEL] = hqp.CascadeQP("quadprog", kernel="numba")
    return solvers


def run(n_cases: int, backends: list[str], seed: int, classes: list[str], out=None) -> list[dict]:
    """Solve the cases; one row (dict of :data:`FIELDS`) per case and solver, also to ``out``."""
    F, lexref = _load()
    solvers = _solvers(backends)
    writer = csv.DictWriter(out, FIELDS) if out is not None else None
    if writer is not None:
        writer.writeheader()
    rows: list[dict] = []
    for i in range(n_cases):
        name = classes[i % len(classes)]
        case_seed = seed * 1_000_003 + i // len(classes)
        levels = F.case(name, case_seed)
        ref = lexref.solve(F.to_bounds(levels, F.n_vars(levels)))
        todo = solvers.items() if ref.certified else [("reference", None)]
        tasks = F.to_hqp(levels)
        for b, solver in todo:
            row = {"class": name, "seed": case_seed, "solver": b, "first_wrong": "",
                   "fallback": 0, "ms": ""}  # fmt: skip
            if solver is None:
                row["outcome"] = "uncertified"
            else:
                row.update(_judge(F, solver, tasks, ref.residuals))
            rows.append(row)
            if writer is not None:
                writer.writerow(row)
        if out is not None:
            out.flush()
    return rows


def _judge(F, solver, tasks, want) -> dict:
    t0 = time.perf_counter()
    try:
        sol = solver.solve(tasks)
    except Exception:  # noqa: BLE001 - counting every failure is the point
        return {"outcome": "raised"}
    ms = 1e3 * (time.perf_counter() - t0)
    k = F.first_wrong_level(sol.residuals, want)
    return {
        "outcome": "exact" if k is None else "wrong",
        "first_wrong": "" if k is None else k,
        "fallback": int(bool(sol.fallbacks)),
        "ms": f"{ms:.3f}",
    }


def table(rows: list[dict]) -> str:
    """Markdown table per solver and class (orders of first appearance), totals per solver."""
    solvers = list(dict.fromkeys(r["solver"] for r in rows if r["solver"] != "reference"))
    classes = list(dict.fromkeys(r["class"] for r in rows))
    cells: dict = defaultdict(lambda: defaultdict(int))
    times: dict = defaultdict(list)
    for r in rows:
        if r["outcome"] == "uncertified":
            continue
        for key in ((r["solver"], r["class"]), (r["solver"], None)):
            cell = cells[key]
            cell["cases"] += 1
            cell[r["outcome"]] += 1
            cell["fallback"] += int(r["fallback"])
            if r["ms"] != "":
                times[key].append(float(r["ms"]))
    head = "| solver | class | cases | exact | wrong | raised | fallback | median ms |"
    lines = [head, "|---|---|---:|---:|---:|---:|---:|---:|"]
    for b in solvers:
        for name in classes:
            lines.append(_row(b, name, cells[(b, name)], times[(b, name)]))
        lines.append(_row(f"**{b}**", "**all**", cells[(b, None)], times[(b, None)]))
    skipped = sum(r["outcome"] == "uncertified" for r in rows)
    judged = len({(r["class"], r["seed"]) for r in rows if r["outcome"] != "uncertified"})
    lines.append(f"\nCases judged: {judged}; reference not certified (not judged): {skipped}")
    return "\n".join(lines)


def _row(b, name, cell, ts) -> str:
    med = f"{statistics.median(ts):.2f}" if ts else "–"
    return (
        f"| {b} | {name} | {cell['cases']} | {cell['exact']} | {cell['wrong']} | "
        f"{cell['raised']} | {cell['fallback']} | {med} |"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--backends", nargs="*", default=None, help=f"backends and/or {KERNEL!r}")
    parser.add_argument("--classes", nargs="*", default=None)
    parser.add_argument("--out", type=Path, default=None, help="CSV written as the run goes")
    parser.add_argument("--table", type=Path, default=None, help="print the table of a CSV")
    args = parser.parse_args(argv)
    if args.table is not None:
        with open(args.table, newline="") as fh:
            print(table(list(csv.DictReader(fh))))
        return
    F, _ = _load()
    installed = hqp.available_backends()
    backends = args.backends or [*[b for b in PREFERRED_BACKENDS if b in installed], KERNEL]
    classes = args.classes or list(F.CLASSES)
    unknown = sorted(set(classes) - set(F.CLASSES))
    if unknown:
        parser.error(f"unknown classes {unknown}; choose from {list(F.CLASSES)}")
    warnings.simplefilter("ignore")
    t0 = time.perf_counter()
    if args.out is None:
        rows = run(args.cases, backends, args.seed, classes)
    else:
        with open(args.out, "w", newline="") as fh:
            rows = run(args.cases, backends, args.seed, classes, fh)
    print(table(rows))
    print(f"{args.cases} cases, seed {args.seed}, {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
