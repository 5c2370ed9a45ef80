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
beyond), *unrepresentable* (beyond double precision, below), *raised* (any exception),
*fallback* (``Solution.fallbacks`` not empty) and the median solve time. A case whose reference
does not certify itself is judged by the 50-digit solve of ``tests/lexmp.py`` alone where that
one certifies; cases neither certifies are counted apart and judge nothing.

Where a solver is *wrong* against ``lexref`` (double precision), the case is settled against the
50-digit optimum of ``tests/lexmp.py`` (its own lexicographic active-set solve, structures
suggested by the reference's and the solvers' points) when it certifies itself;
the criterion stays the same. The exact optimum (its minimum-norm point, as the solvers') is then
rounded to double and its levels evaluated in exact arithmetic: if even that point misses the
criterion, no double-precision answer need meet it, and a solver no farther than the rounded
optimum counts *unrepresentable* (neither exact nor wrong; the table lists how far the rounded
optimum is).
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
FIELDS = (
    "class",
    "seed",
    "solver",
    "outcome",
    "first_wrong",
    "fallback",
    "ms",
    "judged_by",
    "note",
)
#: Outcomes of a judged case, in the table's column order. *unrepresentable*: the case's level
#: optima are not
#: met, to the criterion, even by the exact (50-digit) optimum correctly rounded to double, and
#: the solver is no farther from them than that rounded optimum (docs/numerics.md §6).
OUTCOMES = ("exact", "wrong", "unrepresentable", "raised")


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


def _lexmp():
    """The 50-digit check of ``tests/lexmp.py``, or None without mpmath."""
    try:
        import lexmp  # type: ignore[import-not-found]  # tests/, on sys.path (_load)
    except ImportError:
        return None
    return lexmp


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
        case_rows = judge_case(F, lexref, solvers, name, seed * 1_000_003 + i // len(classes))
        rows += case_rows
        if writer is not None:
            writer.writerows(case_rows)
            out.flush()
    return rows


def judge_case(F, lexref, solvers: dict, name: str, case_seed: int) -> list[dict]:
    """The rows of one case (class ``name``, seed ``case_seed``): one per solver, judged."""
    levels = F.case(name, case_seed)
    bounds = F.to_bounds(levels, F.n_vars(levels))
    ref = lexref.solve(bounds)
    # Not certified: the solvers run all the same, and the 50-digit solve judges if it can.
    judge_anyway = not ref.certified and _lexmp() is not None
    if not (ref.certified or judge_anyway):
        return [_uncertified(name, case_seed)]
    tasks = F.to_hqp(levels)
    case_rows: list[dict] = []
    got: list[object] = []  # each solver's x (None where it raised)
    for b, solver in solvers.items():
        row = {"class": name, "seed": case_seed, "solver": b, "first_wrong": "",
               "fallback": 0, "ms": "", "judged_by": "lexref", "note": ""}  # fmt: skip
        judged, x = _judge(F, solver, tasks, ref.residuals)
        row.update(judged)
        got.append(x)
        case_rows.append(row)
    if judge_anyway:
        if not _settle(F, bounds, case_rows, got, None):
            return [_uncertified(name, case_seed)]
    elif any(r["outcome"] == "wrong" for r in case_rows):
        _settle(F, bounds, case_rows, got, ref.x)
    return case_rows


def _uncertified(name: str, seed: int) -> dict:
    """The one row of a case that neither reference certifies (it judges nothing)."""
    return {"class": name, "seed": seed, "solver": "reference", "outcome": "uncertified",
            "first_wrong": "", "fallback": 0, "ms": "", "judged_by": "", "note": ""}  # fmt: skip


def _judge(F, solver, tasks, want) -> tuple[dict, object]:
    """Outcome against the double-precision reference, and the answer ``x`` (None if raised)."""
    t0 = time.perf_counter()
    try:
        sol = solver.solve(tasks)
    except Exception:  # noqa: BLE001 - counting every failure is the point
        return {"outcome": "raised"}, None
    ms = 1e3 * (time.perf_counter() - t0)
    k = F.first_wrong_level(sol.residuals, want)
    judged = {
        "outcome": "exact" if k is None else "wrong",
        "first_wrong": "" if k is None else k,
        "fallback": int(bool(sol.fallbacks)),
        "ms": f"{ms:.3f}",
    }
    return judged, sol.x


def _settle(F, bounds, case_rows, got, ref_x=None) -> bool:
    """Re-judge a case some solver got *wrong* against the 50-digit optimum (tests/lexmp.py).

    Only where that check certifies itself (else the double-precision reference stands, as in
    tests/test_fuzz_properties.py). The criterion is unchanged; only the reference is exact, and
    each solver's answer ``x`` is evaluated exactly too (``Solution.residuals`` are computed in
    double: a row of norm 1.6e6 at ‖ẏ‖ = 2.8e5 carries an error of ~1e-4 in its residual, which
    made a level of ‖w‖² 5.6e-11 read 1.4e-9 on ``scaled`` 5000209).
    Then the exact optimum is rounded to double and its levels evaluated in exact arithmetic:
    when even that point misses the criterion the case is beyond double precision, and a solver
    is *unrepresentable* there (not exact, not wrong) when its first missed level is not before
    the rounded optimum's and, at the same level, it is no farther from the optimum than that
    point (docs/numerics.md §6). The double-precision reference's own point ``ref_x`` is a
    double too: when it meets the criterion (exact arithmetic) the case is representable, even
    if the rounded optimum is not (``scaled`` 77000466: level 0 2.6e-10 rounded, 0 at
    ``ref_x``). Without ``ref_x`` (the reference did not certify) this judges the case alone.
    Returns whether the 50-digit solve certified itself (else nothing was changed)."""
    lexmp = _lexmp()
    if lexmp is None:
        return False
    # The answers only suggest structures to try where the reference's does not certify; the
    # 50-digit certificate is lexmp's own (tests/lexmp.py).
    exact = lexmp.solve(bounds, [x for x in got if x is not None])
    if not exact.certified:
        return False
    want = exact.residuals
    rounded = lexmp.exact_residuals(bounds, exact.x)
    k_r = F.first_wrong_level(rounded, want)
    if k_r is not None and ref_x is not None:
        at_ref = lexmp.exact_residuals(bounds, ref_x)
        k_ref = F.first_wrong_level(at_ref, want)
        if k_ref is None or k_ref > k_r:  # a double that does better than the rounded optimum
            rounded, k_r = at_ref, k_ref
    note = "" if k_r is None else _how_far(k_r, rounded[k_r], want[k_r])
    for row, x in zip(case_rows, got, strict=True):
        if row["outcome"] not in ("exact", "wrong"):
            continue
        row["judged_by"] = "lexmp" if ref_x is not None else "lexmp-alone"
        residuals = lexmp.exact_residuals(bounds, x)  # exact, as the 50-digit optimum's
        k = F.first_wrong_level(residuals, want)
        row["first_wrong"] = "" if k is None else k
        if k is None:
            row["outcome"] = "exact"
        elif k_r is not None and (
            k > k_r or (k == k_r and abs(residuals[k] - want[k]) <= abs(rounded[k] - want[k]))
        ):
            row["outcome"], row["note"] = "unrepresentable", note
        else:
            row["outcome"] = "wrong"
            row["note"] = note
    return True


def _how_far(k: int, got: float, want: float) -> str:
    allowed = 1e-8 * abs(want) + 1e-10  # fuzz_cases.exact
    return (
        f"rounded optimum: level {k} ‖w‖² {got:.3g} vs {want:.3g} "
        f"({abs(got - want) / allowed:.3g}× the criterion)"
    )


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
    head = (
        "| solver | class | cases | exact | wrong | unrepresentable | raised | fallback "
        "| median ms |"
    )
    lines = [head, "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for b in solvers:
        for name in classes:
            lines.append(_row(b, name, cells[(b, name)], times[(b, name)]))
        lines.append(_row(f"**{b}**", "**all**", cells[(b, None)], times[(b, None)]))
    skipped = sum(r["outcome"] == "uncertified" for r in rows)
    judged = len({(r["class"], r["seed"]) for r in rows if r["outcome"] != "uncertified"})
    by_mp = {(r["class"], r["seed"]) for r in rows if r.get("judged_by", "").startswith("lexmp")}
    alone = {(r["class"], r["seed"]) for r in rows if r.get("judged_by") == "lexmp-alone"}
    lines.append(
        f"\nCases judged: {judged} ({len(by_mp)} settled by the 50-digit optimum, {len(alone)} "
        f"of them judged by it alone: lexref did not certify); neither reference certified "
        f"(not judged): {skipped}"
    )
    lines += _case_list(rows)
    return "\n".join(lines)


def _case_list(rows: list[dict]) -> list[str]:
    """One line per case not exact on some solver: who, at which level, and the rounded
    optimum's own distance when the case is beyond double precision."""
    cases: dict = defaultdict(list)
    notes: dict = {}
    for r in rows:
        if r["outcome"] in ("wrong", "unrepresentable", "raised"):
            key = (r["class"], r["seed"])
            cases[key].append(f"{r['solver']} {r['outcome']} {r['first_wrong']}".rstrip())
            if r.get("note"):
                notes[key] = r["note"]
    lines = (
        ["", "Cases not exact on some solver (solver outcome first-wrong-level):"] if cases else []
    )
    for (name, seed), what in cases.items():
        extra = f"; {notes[(name, seed)]}" if (name, seed) in notes else ""
        lines.append(f"* {name} {seed}: {', '.join(what)}{extra}")
    return lines


def _row(b, name, cell, ts) -> str:
    med = f"{statistics.median(ts):.2f}" if ts else "–"
    return (
        f"| {b} | {name} | {cell['cases']} | {cell['exact']} | {cell['wrong']} | "
        f"{cell['unrepresentable']} | {cell['raised']} | {cell['fallback']} | {med} |"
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
