"""Least-squares levels with large residuals are placed to the last place of ẏ
(:mod:`hqp.free_gradient`, docs/numerics.md §2 step 10, "Large residuals").

Fuzz case ``near-singular`` 1228004169 (the one case of fresh seed 1228 wrong on every backend):
level 4 keeps ‖w‖² = 1.5e11 on rows whose constraints from the levels above are near-singular
(σ_min 1.3e-6), and the double-precision correction left ẏ 2e-5 off along the one direction
that level fixes; level 5 came out 2.2e-8 relative off.
"""

from __future__ import annotations

import math
import warnings
from fractions import Fraction

import fuzz_cases as F
import numpy as np
import pytest

import hqp
import hqp.level_order
import hqp.refine
from hqp.backends import PREFERRED_BACKENDS
from hqp.exact import accurate_transpose_products, double_double_residuals

lexmp = pytest.importorskip("lexmp")

BACKENDS = [b for b in PREFERRED_BACKENDS if b in hqp.available_backends()]
CASE = ("near-singular", 1228004169)


def _solve(backend="quadprog", kernel="numpy"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return hqp.CascadeQP(backend, kernel=kernel).solve(F.to_hqp(F.case(*CASE)))


@pytest.fixture(scope="module")
def optimum():
    levels = F.case(*CASE)
    bounds = F.to_bounds(levels, F.n_vars(levels))
    exact = lexmp.solve(bounds, [_solve().x])
    assert exact.certified
    return bounds, exact


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_level_with_a_large_residual_is_placed_to_the_last_place_on_every_backend(
    backend, optimum
):
    bounds, exact = optimum
    sol = _solve(backend)
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) is None


def test_without_the_polish_the_large_residual_leaves_a_lower_level_off(optimum, monkeypatch):
    # The criterion can fail: the refinement alone misses level 5.
    bounds, exact = optimum
    monkeypatch.setattr(hqp.refine, "polish", lambda levels, x, num, structure: x)
    sol = _solve()
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) == 5


def test_the_kernel_hands_that_case_to_the_polishing_numpy_path(optimum):
    pytest.importorskip("numba")
    bounds, exact = optimum
    sol = _solve(kernel="numba")
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) is None


def _exact(A, x, b):
    return [
        sum((Fraction(a) * Fraction(v) for a, v in zip(row, x, strict=True)), Fraction(0))
        - Fraction(bi)
        for row, bi in zip(A, b, strict=True)
    ]


def test_double_double_residuals_carry_the_exact_residual_to_106_bits():
    rng = np.random.default_rng(3)
    A = rng.standard_normal((6, 5)) * 10.0 ** rng.integers(-6, 7, (6, 1))
    x = rng.standard_normal(5) * 1e5
    b = A @ x + rng.standard_normal(6)  # large products, residual of order 1: cancellation
    hi, lo = double_double_residuals(A, x, b)
    for h, l_, want in zip(hi, lo, _exact(A, x, b), strict=True):
        assert h == float(want)  # correctly rounded
        assert abs(Fraction(h) + Fraction(l_) - want) <= abs(want) * Fraction(2) ** -104
    # can fail: the plain residual loses the low part
    plain = A @ x - b
    assert any(
        abs(Fraction(p) - w) > abs(w) * Fraction(2) ** -60
        for p, w in zip(plain, _exact(A, x, b), strict=True)
    )


def test_transpose_products_are_correctly_rounded_sums_of_exact_products():
    rng = np.random.default_rng(4)
    A, C = rng.standard_normal((4, 3)) * 1e6, rng.standard_normal((2, 3))
    v, lam = rng.standard_normal(4), rng.standard_normal(2) * 1e12
    small = rng.standard_normal(3) * 1e-20
    got = accurate_transpose_products([(A, v), (C, lam)], small)
    for j in range(3):
        exact = sum(Fraction(A[i, j]) * Fraction(v[i]) for i in range(4)) + sum(
            Fraction(C[i, j]) * Fraction(lam[i]) for i in range(2)
        )
        # correctly rounded up to the double addition of ``small``
        want = float(exact)
        assert math.isclose(got[j], want + small[j], rel_tol=0, abs_tol=abs(want) * 2**-52)


def _judged(name, seed):
    """Fuzz case ``(name, seed)``: its bounds, tasks and certified 50-digit optimum."""
    levels = F.case(name, seed)
    bounds = F.to_bounds(levels, F.n_vars(levels))
    tasks = F.to_hqp(levels)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        answers = {b: hqp.CascadeQP(b).solve(tasks).x for b in BACKENDS}
    exact = lexmp.solve(bounds, list(answers.values()))
    assert exact.certified
    return bounds, tasks, answers, exact


@pytest.mark.filterwarnings("ignore")
def test_a_polish_that_trades_lower_levels_back_is_kept_when_lexicographically_better(
    monkeypatch,
):
    """``near-singular`` 1235003981 (fresh seed 1235): level 4 keeps ‖w‖² = 9 with σ_min
    3.5e-6 left to it; the refined point had level 5 8.2e-9 relative above its optimum and
    levels 6–8 up to 1.5e-8 below theirs. The polish moves ẏ 7.7e-4 along level 4's free
    gradient and gives those back: lexicographically better (level 5 first), worse below.
    Every level below a polished one is corrected again in what it has free, and the polish
    is judged lexicographically: every backend meets every level."""
    bounds, tasks, answers, exact = _judged("near-singular", 1235003981)
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b

    # The criterion can fail: kept only where no level gets worse (the rule before), level 7
    # is missed.
    def nowhere_worse(levels, x, num):
        candidate = hqp.refine.polish(levels, x, num, hqp.refine.AnswerStructure(levels, x, num))
        fa, fb = (
            hqp.level_order.level_values(levels, candidate),
            hqp.level_order.level_values(levels, x),
        )
        keep = hqp.level_order.better_nowhere_worse(levels, fa, fb, float(np.linalg.norm(x)))
        return candidate if keep else x

    monkeypatch.setattr(hqp.refine, "_polished", nowhere_worse)
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == 7


@pytest.mark.filterwarnings("ignore")
def test_a_level_met_to_its_rounding_is_not_polished(monkeypatch):
    """``scaled`` 1238004208 (fresh seed 1238): level 2's rows, of norm 6.7e5 and 5.9e-6, are
    both met by the optimum, and the levels above leave no freedom past them. Level 2's floor
    read as large (the heavy row's round-off over the light row's σ), and the step traded the
    light row's target (5.9e-10 relative, which no level value sees) for the heavy row's
    rounding; level 3, rows of norm 1.9e6, came out 2.5e-8 below its optimum on every backend.
    A level whose residuals are all within their rows' rounding is not polished: every backend
    meets every level."""
    import hqp.free_gradient

    bounds, tasks, answers, exact = _judged("scaled", 1238004208)
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b
    # The criterion can fail: with every level's residual taken as beyond its rounding (the
    # rule before), level 3 is missed (with every component of the free gradient read too,
    # which keeps the step from this case's light direction as well: seed 1243's rule).
    monkeypatch.setattr(hqp.free_gradient, "_beyond_rounding", lambda *args: True)
    monkeypatch.setattr(hqp.free_gradient, "_readable", lambda g: np.ones(g.shape, dtype=bool))
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == 3


def _exact_gauss_newton(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``−(JᵀJ)⁻¹ Jᵀ r`` in 50 digits."""
    import mpmath

    with mpmath.workdps(50):
        A, b = mpmath.matrix(J.tolist()), mpmath.matrix(r.tolist())
        u = -mpmath.lu_solve(A.T * A, A.T * b)
        return np.array([float(v) for v in u])


def test_a_heavy_rows_rounding_makes_no_step_along_a_direction_only_light_rows_see(
    monkeypatch,
):
    """A row of norm 4e5 left 4e-11 off (its rounding), two rows of norm 3e-6 met: the exact
    Gauss–Newton step is 1e-16 long. The free gradient's component along the light singular
    direction (σ ~ 3e-6) is read only to ``eps · ‖g‖``; divided by σ² that round-off was a step
    5e-11 long. Read components only: the step is right to its own size."""
    import hqp.free_gradient as FG

    J = np.array([[3.6e5, 1.7e5], [1e-6, -2e-6], [3e-6, 1e-6]])
    r = np.array([4e-11, 0.0, 0.0])
    _, sv, Vt = np.linalg.svd(J, full_matrices=False)
    step = FG._gauss_newton(J, r, np.zeros(3), np.zeros((0, 2)), np.eye(2), sv, Vt)
    exact = _exact_gauss_newton(J, r)
    assert np.linalg.norm(step - exact) <= np.linalg.norm(exact)
    # The criterion can fail: reading every component, the step is round-off 1e5 times its size.
    monkeypatch.setattr(FG, "_readable", lambda g: np.ones(g.shape, dtype=bool))
    step = FG._gauss_newton(J, r, np.zeros(3), np.zeros((0, 2)), np.eye(2), sv, Vt)
    assert np.linalg.norm(step - exact) > 100 * np.linalg.norm(exact)


@pytest.mark.filterwarnings("ignore")
def test_a_level_fixed_by_light_rows_is_not_polished_by_round_off(monkeypatch):
    """``scaled`` 1243004331 (fresh seed 1243): level 5's last free direction is seen only by
    rows of norm 3e-6 and 9e-6 beside one of 3.6e5; the polish stepped 7e-8 along it on the
    heavy row's rounding, level 5 rose by 7e-23 (a tie) and level 6 came out 2.1e-8 relative
    below its optimum on osqp, quadprog and the kernel. Every backend meets every level."""
    import hqp.free_gradient as FG

    bounds, tasks, answers, exact = _judged("scaled", 1243004331)
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b
    # The criterion can fail: reading every component of the free gradient, level 6 is missed.
    monkeypatch.setattr(FG, "_readable", lambda g: np.ones(g.shape, dtype=bool))
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == 6
