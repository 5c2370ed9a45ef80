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

Only where the double correction's floor, ``eps · ‖Jᵀr‖ · κ(C) / σ_min(JZ)²``, exceeds
``ẏ``'s own resolution ``eps · ‖ẏ‖``; a step larger than :data:`POLISH_STEP_FLOORS` floors
means the structure read off is not the answer's, and the polish gives up. The caller
(:func:`hqp.refine.refine`) keeps the polished point only if it is better at some level and
worse at none.
"""

from __future__ import annotations

import numpy as np

from .exact import (
    _SPLIT_LIMIT,
    accurate_transpose_products,
    double_double_residuals,
    within_rounding,
)
from .hierarchy import StackedLevel
from .numerics import (
    MULTIPLIER_REFINEMENTS,
    POLISH_STEP_FLOORS,
    RESIDUAL_ROUNDINGS,
    CascadeNumerics,
    numerical_rank,
)


def polish(levels: list[StackedLevel], x: np.ndarray, num: CascadeNumerics, structure):
    """``x`` polished level by level (module docstring), or ``x`` itself where no level needs
    it or the polish gives up. ``structure``: the refinement's reading of ``x``
    (:class:`hqp.answer_structure.AnswerStructure`)."""
    if not np.all(np.abs(x) < _SPLIT_LIMIT):
        return x
    eps = np.finfo(float).eps
    C = structure.H
    y = x.copy()
    needed = False
    for J, target, _ in structure.ls:
        if J.shape[0] == 0:
            continue
        if np.abs(J).max() >= _SPLIT_LIMIT:
            return x  # beyond error-free products (hqp.exact)
        Z, kappa = _free_space(C, y.size, num)
        rank = numerical_rank(np.linalg.svd(_unit(J) @ Z, compute_uv=False), num.rank_tol)
        if rank:
            _, sv, Vt = np.linalg.svd(J @ Z, full_matrices=False)
            # the free basis is orthogonal to C only to eps / σ_min(C): times the balanced part
            # of the gradient (as large as ‖Jᵀr‖), that is the double correction's floor
            floor = eps * float(np.linalg.norm(J.T @ (J @ y - target))) * kappa / sv[rank - 1] ** 2
            at_floor = floor > eps * float(np.linalg.norm(y))
            if at_floor or needed:
                hi, lo = double_double_residuals(J, y, target)
                at_floor = at_floor and _beyond_rounding(J, y, target, hi + lo)
            if at_floor or needed:  # (hi, lo computed above: this test implies that one)
                step = Z @ _gauss_newton(J, hi, lo, C, Z, sv[:rank], Vt[:rank])
                if at_floor and not np.linalg.norm(step) <= POLISH_STEP_FLOORS * floor:
                    return x  # not a correction at the floor: the structure is not the answer's
                needed = True
                y = y + step
        C = np.vstack([C, J])
    return y if needed else x


def _beyond_rounding(J: np.ndarray, y: np.ndarray, target: np.ndarray, r: np.ndarray) -> bool:
    """Is some row's residual ``r`` beyond its own rounding (:func:`hqp.exact.within_rounding`)?
    A level whose rows are all met to that is at the rounding of ``ẏ``: its floor is the
    round-off's, and a step on it trades a light row's exactness for a heavy row's rounding
    (fuzz ``scaled`` 1238004208: level 2's rows of norm 6.7e5 and 5.9e-6, both met by the
    optimum; the step left the light one 5.9e-10 relative off, which no level value sees, and
    level 3, rows of norm 1.9e6, 2.5e-8 below its optimum)."""
    return not bool(within_rounding(J, y, target, r).all())


def _unit(A: np.ndarray) -> np.ndarray:
    """``A`` with unit rows (zero rows left as they are)."""
    return A / np.maximum(np.linalg.norm(A, axis=1), 1e-300)[:, None]


def _free_space(C: np.ndarray, n: int, num: CascadeNumerics) -> tuple[np.ndarray, float]:
    """An orthonormal basis of what the rows ``C`` leave free, and ``κ(C) = 1 / σ_min`` of its
    unit rows over the singular values the rank keeps (1 if none), from one SVD."""
    if C.shape[0] == 0:
        return np.eye(n), 1.0
    _, sv, Vt = np.linalg.svd(_unit(C), full_matrices=True)
    rank = numerical_rank(sv, num.rank_tol)
    return Vt[rank:].T, float(max(1.0, 1.0 / sv[rank - 1])) if rank else 1.0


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
    g = Vt @ (Z.T @ free)
    return -(Vt.T @ (np.where(_readable(g), g, 0.0) / sv**2))


def _readable(g: np.ndarray) -> np.ndarray:
    """Which components of the free gradient along the singular directions of ``JZ`` are
    beyond the rounding of that projection (``eps · ‖g‖``, :data:`RESIDUAL_ROUNDINGS` units)?
    The others are round-off, and divided by ``σ²`` a step of round-off along the weakest
    direction: a row of norm 3.6e5 left at its rounding puts ``eps`` of its gradient into the
    direction (σ = 1e-7 next to 1.6e5) only rows of norm 3e-6 see; the step, 7e-8 long, raised
    level 5 by 7e-23 — within every tie — and took level 6 2.1e-8 relative *below* its
    optimum (fuzz ``scaled`` 1243004331 on osqp, quadprog and the kernel)."""
    return np.abs(g) > RESIDUAL_ROUNDINGS * np.finfo(float).eps * np.linalg.norm(g)
