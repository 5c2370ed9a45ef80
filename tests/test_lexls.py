"""The LexLS test problem ``tests/data/lexls/test_01.dat`` (88 variables, 5 levels).

Known answer (README beside the file): levels 0-3 are met exactly, level 4's minimal squared
violation is 1.588896 (7 significant digits). The reference value used here is the level-4
violation of LexLS's own stored ``#Solution`` evaluated with the independent parser in
``references.py`` (1.5888960 to 8 digits); the stored solution is also KKT-certified here, so the
reference is the optimum and not merely an upper bound.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import references as R

import hqp

DATA = Path(__file__).resolve().parent / "data" / "lexls" / "test_01.dat"
README_VALUE = 1.588896
LEVEL_TOL = 1e-6
BIG = 1e12  # LexLS writes "no bound" as +-1e12 in this file


@pytest.fixture(scope="module")
def path():
    if not DATA.is_file():
        pytest.fail(
            f"LexLS test problem not found at {DATA} (shipped in tests/data/lexls/); "
            "this test must not be skipped"
        )
    return DATA


@pytest.fixture(scope="module")
def problem(path):
    return R.parse_lexls(path)


@pytest.fixture(scope="module")
def reference(problem):
    """Per-level ||w_k||^2 of LexLS's stored solution."""
    return R.level_residuals(problem.as_bounds(), problem.solution)


def test_reference_parser_reads_the_announced_sizes(problem):
    assert problem.n == 88
    assert [lv.A.shape[0] for lv in problem.levels] == [74, 33, 3, 2, 97]
    assert [lv.kind for lv in problem.levels] == [
        "bounds",
        "general",
        "general",
        "general",
        "general",
    ]


def test_stored_lexls_solution_meets_the_known_answer(problem, reference):
    assert max(reference[:4]) < 1e-20
    assert abs(reference[4] - README_VALUE) <= 5e-7  # half a unit of the 7th significant digit


def test_stored_lexls_solution_is_kkt_certified(problem):
    """Every level of LexLS's solution satisfies its KKT conditions: 1.5888960 is the optimum."""
    levels = problem.as_bounds()
    for k in range(len(levels)):
        assert R.kkt_certificate(levels, problem.solution, k, active_tol=1e-7) < 1e-8, f"level {k}"


def _canonical_rows(level_tasks):
    """Rows (coefficients, lower, upper, is_equality) of a level, in a canonical order, with
    bounds of magnitude >= 1e12 mapped to +-inf (both mean "free" in this file)."""
    rows = []
    for t in level_tasks:
        lo = np.where(np.abs(t.lower) >= BIG, np.sign(t.lower) * np.inf, t.lower)
        up = np.where(np.abs(t.upper) >= BIG, np.sign(t.upper) * np.inf, t.upper)
        for i in range(t.J.shape[0]):
            rows.append((tuple(t.J[i]), float(lo[i]), float(up[i])))
    return sorted(rows)


def test_read_lexls_gives_the_same_rows_as_the_reference_parser(path, problem):
    levels = hqp.read_lexls(path)
    assert len(levels) == 5
    for k, (tasks, ref) in enumerate(zip(levels, problem.levels, strict=True)):
        assert all(isinstance(t, hqp.Task) for t in tasks)
        assert sum(t.J.shape[0] for t in tasks) == ref.A.shape[0], f"level {k}"

        class _Row:
            def __init__(self, J, lower, upper):
                self.J, self.lower, self.upper = J, lower, upper

        got = _canonical_rows(tasks)
        want = _canonical_rows([_Row(ref.A, ref.lower, ref.upper)])
        assert got == want, f"level {k}: rows differ from the reference parser"


def test_read_lexls_task_types_follow_the_contract(path, problem):
    """General rows: Equality when lb == ub, else Inequality. Simple-bound levels: Inequality
    rows on unit vectors (the file has two bound rows with lb == ub, x85 = 0 and x86 = -0.095)."""
    levels = hqp.read_lexls(path)
    for k, (tasks, ref) in enumerate(zip(levels, problem.levels, strict=True)):
        for t in tasks:
            eq_rows = t.lower == t.upper
            if ref.kind == "bounds":
                assert np.all(np.count_nonzero(t.J, axis=1) == 1) and np.all(t.J.max(axis=1) == 1.0)
                assert isinstance(t, hqp.Inequality), (
                    f"level {k}: simple-bound rows must be Inequality tasks, got "
                    f"{type(t).__name__} {t.name!r} for rows with lb == ub"
                )
            elif isinstance(t, hqp.Equality):
                assert np.all(eq_rows)
            else:
                assert isinstance(t, hqp.Inequality) and not np.any(eq_rows), (
                    f"level {k}: {t.name!r}"
                )


def test_cascade_reaches_the_known_lexls_answer(backend, path, reference):
    levels = hqp.read_lexls(path)
    sol = hqp.CascadeQP(backend=backend).solve(levels)
    want = [0.0, 0.0, 0.0, 0.0, reference[4]]
    errors = [R.level_error(g, w) for g, w in zip(sol.residuals, want, strict=True)]
    assert max(errors) <= LEVEL_TOL, (
        f"{backend}: ||w_k||^2 = {sol.residuals}, expected {want} (errors {errors})"
    )
    assert abs(sol.residuals[4] - README_VALUE) <= LEVEL_TOL * README_VALUE + 5e-7


def test_the_plain_encoding_gives_the_same_answer(backend, problem, reference):
    """One Inequality per objective, equality rows as lower == upper, "free" as ±1e12: the
    way a new user writes the file down (issue #8) must give the same level optima."""
    levels = [
        [hqp.Inequality(lv.A, lower=lv.lower, upper=lv.upper, name=f"objective {k}")]
        for k, lv in enumerate(problem.levels)
    ]
    assert any((lv.lower == lv.upper).any() for lv in problem.levels)
    assert any((np.abs(lv.upper) >= BIG).any() for lv in problem.levels)
    sol = hqp.CascadeQP(backend=backend).solve(levels)
    want = [0.0, 0.0, 0.0, 0.0, reference[4]]
    errors = [R.level_error(g, w) for g, w in zip(sol.residuals, want, strict=True)]
    assert max(errors) <= LEVEL_TOL, f"{backend}: {sol.residuals} (fallbacks {sol.fallbacks})"
