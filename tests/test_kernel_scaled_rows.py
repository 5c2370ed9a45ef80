"""The compiled kernel on rows weighted 1e-6 next to 1e5 (fuzz ``scaled``, docs/numerics.md §2
step 7 and §4): it meets the independent reference on every level, as the numpy cascade does.

Each case failed on the kernel before its fix, with the numpy backends exact:

* 77000425 — the lock test was absolute (``|w| > active_tol``): a row of norm 6e-6 left
  violated by 1.7e-7 was pinned, level 9 came out 3.19 instead of 1.88. Now the numpy path's
  test of unit rows, ``|w| > active_tol · ‖J_i‖ · ‖ẏ‖``.
* 5000109 — the proximal weight ε = 1e-12 weighed as much as a row of norm 1.2e-6 (its part of
  each working-set solve halved), and a held row whose residual had the wrong sign by 1e-14
  hid a better point from the normwise certificate: level 0 ‖w‖² 4e-11 instead of 2e-26 (under
  the 1e-10 criterion), level 1 off by 1e21.
* 5000039 — a lock held by the pull of a row of norm 1e-5, its multiplier's wrong sign hidden
  in the normwise test: level 1 7e-13 instead of 4e-34, level 2 2.4× too low.
"""

from __future__ import annotations

import warnings

import fuzz_cases as F
import lexref
import numpy as np
import pytest

import hqp


@pytest.mark.parametrize("seed", [77000425, 5000109, 5000039])
def test_kernel_meets_the_reference_on_every_level_of_scaled_rows(seed):
    levels = F.case("scaled", seed)
    ref = lexref.solve(F.to_bounds(levels, F.n_vars(levels)))
    assert ref.certified
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = hqp.CascadeQP("quadprog", kernel="numba").solve(F.to_hqp(levels))
    k = F.first_wrong_level(sol.residuals, ref.residuals)
    assert k is None, (k, sol.residuals[k], ref.residuals[k], sol.fallbacks)


def test_the_kernel_meets_a_level_whose_gradient_terms_are_tiny_by_itself():
    """``scaled`` 1232003733 (fresh seed 1232): level 3's gradient terms are 1e-9, and the
    kernel's certificate, judged against a floor of 1, passed a point 1.5× above the level's
    optimum; level 4 came out 7× off. Judged relative to the terms, the kernel meets every
    level without the numpy path."""
    pytest.importorskip("lexmp")
    from test_kernel_handover import kernel_case

    *_, sol = kernel_case("scaled", 1232003733)
    assert sol.extras["kernel"] == "numba"


def test_the_certificate_scale_is_the_gradient_terms_with_allowances_not_a_floor():
    from hqp._active_set import _gradient_scale

    rank_tol, roundoff_tol, dual_tol = 1e-9, 1e-13, 1e-9
    # terms of 1e-9 (1232003733's level 3): the scale is theirs, not 1 (can fail: the floor)
    B, res = np.array([[0.5, 0.0], [0.0, 0.07]]), np.array([1.9e-9, 2.2e-8])
    norms, z = np.array([0.5, 0.07]), np.zeros(2)
    scale = _gradient_scale(B, res, res, norms, z, 0.0, 3.2, rank_tol, roundoff_tol, dual_tol)
    terms = np.abs(B).T @ np.abs(res)
    # the terms plus their round-off at ROUNDOFF_TOL (1e-13 · 0.8, over DUAL_TOL): 8e-5
    assert terms.max() <= scale < 1e-3
    # a violated row the locks leave no freedom to (q1-3-position-above-ha): B is round-off,
    # its gradient 5e-18 is within what the dropped direction allows
    B, res = np.array([[8.06e-17, 1.44e-17]]), np.array([0.0608])
    scale = _gradient_scale(B, res, -res, np.ones(1), z, 0.0, 0.88, rank_tol, roundoff_tol,
                            dual_tol)  # fmt: skip
    gradient = np.abs(B.T @ res).max()
    assert gradient <= dual_tol * scale
    # can fail: without the dropped-direction allowance it is not
    bare = _gradient_scale(B, res, -res, np.ones(1), z, 0.0, 0.88, 0.0, roundoff_tol, dual_tol)
    assert gradient > dual_tol * bare


#: Fuzz ``scaled`` 1244003733 (fresh seed 1244): level 0's least-squares rows have norms 3.2e-3,
#: 0.11 and 3.2e5; in the pivot order, the heavy row last, the kernel's Householder QR of the
#: weighted rows blurred the light ones by ``eps`` of the heavy one, and with 0.24 of residual
#: on them the step along the direction only they fix was 1e-8 off: level 1 1.6e-7 high.
WEIGHTED_SEED = 1244003733


def _weighted_rows():
    """Level 0's rows of that case at their targets (the inequality at its lower bound, as at
    the optimum), their norms, and the least-squares solution in 50 digits."""
    import mpmath

    A, lo, _ = F.to_bounds(F.case("scaled", WEIGHTED_SEED), 2)[0]
    with mpmath.workdps(50):
        M, t = mpmath.matrix(A.tolist()), mpmath.matrix(lo.tolist())
        exact = mpmath.lu_solve(M.T * M, M.T * t)
    return A, lo, np.linalg.norm(A, axis=1), np.array([float(v) for v in exact])


def test_the_kernels_weighted_least_squares_are_row_wise_stable(monkeypatch):
    """Rows sorted heaviest first (``hqp._linalg.heaviest_first``): the kernel's solve is within
    ``eps · κ`` of the 50-digit one (κ of the rows, 3e6), the bound of a backward-stable solve."""
    import hqp._linalg as L

    A, target, norms, exact = _weighted_rows()
    bound = np.finfo(float).eps * np.linalg.cond(A) * np.linalg.norm(exact)
    u, _, _ = L.min_norm_lstsq(A, target, 0.0, 1e-9, norms)
    assert np.linalg.norm(u - exact) <= bound
    # The criterion can fail: in the pivot order (the uncompiled function, the sort left out)
    # the solve is 1e-8 off.
    monkeypatch.setattr(L, "heaviest_first", lambda norms, perm, m: np.arange(m))
    u, _, _ = L.min_norm_lstsq.py_func(A, target, 0.0, 1e-9, norms)
    assert np.linalg.norm(u - exact) > bound


@pytest.mark.filterwarnings("ignore")
def test_the_kernels_own_answer_meets_every_level_with_rows_of_such_weights():
    lexmp = pytest.importorskip("lexmp")
    levels = F.case("scaled", WEIGHTED_SEED)
    bounds = F.to_bounds(levels, F.n_vars(levels))
    sol = hqp.CascadeQP("quadprog", kernel="numba").solve(F.to_hqp(levels))
    assert sol.extras["kernel"] == "numba"  # its own answer, not the numpy path's
    exact = lexmp.solve(bounds, [sol.x])
    assert exact.certified
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) is None
