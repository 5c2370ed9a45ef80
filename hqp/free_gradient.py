"""Least-squares levels with large residuals, polished through their free gradient in
double-double (docs/numerics.md §2 step 10, "Large residuals").

The refinement (:mod:`hqp.refine`) computes each least-squares level's correction in double
from exactly rounded residuals. Where the level keeps a large residual ``r`` (an infeasible
level: ``‖r‖`` = 3.9e5 on unit rows), projecting it onto the directions the level fixes
carries ``eps · ‖r‖`` of round-off, and the correction places ``ẏ`` along a direction of
singular value ``σ`` only to ``eps · ‖r‖ / σ`` — beyond the last place of ``ẏ`` when
``‖r‖ / σ > ‖ẏ‖``, and a lower level sees it (fuzz ``near-singular`` 1228004169: level 5
2.2e-8 relative off on every backend, the one case of fresh seed 1228 wrong on all of them).

The level's optimality condition is that its gradient ``g = Jᵀ r`` lie in the span of the
rows that constrain it (held rows and the least-squares rows of the levels above, ``C``):
``g = Cᵀ λ``. Here ``r`` is kept in double-double (:func:`hqp.exact.double_double_residuals`),
``g`` is summed from error-free products, and the multipliers ``λ`` are found by least squares
and refined (:data:`MULTIPLIER_REFINEMENTS`) against ``g − Cᵀ λ`` evaluated with error-free
products too, so that the part of ``g`` the constraints balance — as large as ``‖r‖`` — cancels
exactly and what is left, the free gradient, is accurate to its own size. One Gauss–Newton
step on it, ``u = −(JZ)⁺ (JZ)⁺ᵀ Zᵀ g_free`` (``Z`` the free space), then moves ``ẏ``.

Only where the double correction's floor exceeds ``ẏ``'s own resolution (``‖r‖ / σ_min >
‖ẏ‖`` on some level), and the polished point is kept only if it is lexicographically better
(exact residuals, the refinement's ties): a step larger than the floor it corrects means the
structure read off is not the answer's, and the polish gives up.
"""

from __future__ import annotations

import numpy as np

from .exact import _SPLIT_LIMIT, accurate_transpose_products, double_double_residuals
from .hierarchy import StackedLevel
from .numerics import MULTIPLIER_REFINEMENTS, POLISH_STEP_FLOORS, CascadeNumerics, numerical_rank


def polish(levels: list[StackedLevel], x: np.ndarray, num: CascadeNumerics, structure):
    """``x`` polished level by level (module docstring), or ``x`` itself where no level needs
    it or the polish gives up. ``structure``: the refinement's reading of ``x``
    (:class:`hqp.refine._Structure`)."""
    if not np.all(np.abs(x) < _SPLIT_LIMIT) or not any(
        np.all(np.abs(J) < _SPLIT_LIMIT) and J.size for J, _, _ in structure.ls
    ):
        return x
    eps = np.finfo(float).eps
    C = structure.H
    y = x.copy()
    needed = False
    for J, target, _ in structure.ls:
        if J.shape[0] == 0:
            continue
        if np.abs(J).max() >= _SPLIT_LIMIT:
            return x
        Z = _free_space(C, y.size, num)
        if Z.shape[1] == 0:
            C = np.vstack([C, J])
            continue
        unit = J / np.maximum(np.linalg.norm(J, axis=1), 1e-300)[:, None]
        rank = numerical_rank(np.linalg.svd(unit @ Z, compute_uv=False), num.rank_tol)
        _, sv, Vt = np.linalg.svd(J @ Z, full_matrices=False)
        if rank == 0:
            C = np.vstack([C, J])
            continue
        hi, lo = double_double_residuals(J, y, target)
        # the free basis is orthogonal to C only to eps / σ_min(C): times the balanced part of
        # the gradient (as large as ‖Jᵀr‖), that is the double correction's floor
        floor = eps * float(np.linalg.norm(J.T @ hi)) * _conditioning(C, num) / sv[rank - 1] ** 2
        if floor > eps * float(np.linalg.norm(y)):
            needed = True
            step = Z @ _gauss_newton(J, hi, lo, C, Z, sv[:rank], Vt[:rank])
            if not np.linalg.norm(step) <= POLISH_STEP_FLOORS * floor:
                return x  # not a correction at the floor: the structure is not the answer's
            y = y + step
        C = np.vstack([C, J])
    return y if needed else x


def _conditioning(C: np.ndarray, num: CascadeNumerics) -> float:
    """``1 / σ_min`` of the unit rows ``C`` over the singular values the rank keeps (1 if
    none)."""
    if C.shape[0] == 0:
        return 1.0
    unit = C / np.maximum(np.linalg.norm(C, axis=1), 1e-300)[:, None]
    sv = np.linalg.svd(unit, compute_uv=False)
    rank = numerical_rank(sv, num.rank_tol)
    return float(max(1.0, 1.0 / sv[rank - 1])) if rank else 1.0


def _free_space(C: np.ndarray, n: int, num: CascadeNumerics) -> np.ndarray:
    """An orthonormal basis of what the rows ``C`` leave free."""
    if C.shape[0] == 0:
        return np.eye(n)
    unit = C / np.maximum(np.linalg.norm(C, axis=1), 1e-300)[:, None]
    _, sv, Vt = np.linalg.svd(unit, full_matrices=True)
    return Vt[numerical_rank(sv, num.rank_tol) :].T


def _gauss_newton(J, hi, lo, C, Z, sv, Vt) -> np.ndarray:
    """``u`` of the step ``Z u`` on the level's free gradient (module docstring):
    ``Jᵀ(hi + lo) − Cᵀλ`` summed at once, error-free products, ``λ`` refined against it."""
    small = J.T @ lo
    free = accurate_transpose_products([(J, hi)], small)
    if C.shape[0]:
        lam = np.zeros(C.shape[0])
        for _ in range(MULTIPLIER_REFINEMENTS):
            lam = lam + np.linalg.lstsq(C.T, free, rcond=None)[0]
            free = accurate_transpose_products([(J, hi), (C, -lam)], small)
    return -(Vt.T @ ((Vt @ (Z.T @ free)) / sv**2))
