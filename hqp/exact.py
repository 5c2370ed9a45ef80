"""Exactly rounded residuals: ``A x − b`` with every product error-free (Dekker's splitting)
and the sum correctly rounded (:func:`math.fsum`), for the refinement (:mod:`hqp.refine`) and
the comparisons of its candidates (:mod:`hqp.level_order`)."""

from __future__ import annotations

import math

import numpy as np

from .numerics import RESIDUAL_ROUNDINGS

_SPLIT = 134217729.0  # 2**27 + 1: Dekker's splitting of a double into two 26-bit halves
#: Entries beyond this overflow Dekker's splitting; such rows keep the plain residual.
_SPLIT_LIMIT = 1e150


def exact_residuals(A: np.ndarray, x: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``A x − b``, each entry correctly rounded (plain arithmetic if an entry is huge)."""
    if A.size == 0:
        return -b.astype(float)
    if np.abs(A).max() > _SPLIT_LIMIT or np.abs(x).max(initial=0.0) > _SPLIT_LIMIT:
        return A @ x - b
    terms = _product_terms(A, x)
    return np.array([math.fsum([*row, -float(b[i])]) for i, row in enumerate(terms)], dtype=float)


def exact_interval_residuals(
    A: np.ndarray, x: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> np.ndarray:
    """How far ``A x`` lies outside ``[lower, upper]`` (0 inside), each entry correctly rounded:
    the bound enters the exact sum, so a residual far below the bound's own last place (1.5e-5
    at a target of 1.6e11, whose unit there is 3e-5) is still seen."""
    finite_lo, finite_up = np.isfinite(lower), np.isfinite(upper)
    below = exact_residuals(A, x, np.where(finite_lo, lower, 0.0))
    if np.array_equal(lower, upper):
        above = below
    else:
        above = exact_residuals(A, x, np.where(finite_up, upper, 0.0))
    w = np.where(finite_lo & (below < 0), below, 0.0)
    return np.where(finite_up & (above > 0), above, w)


def within_rounding(A: np.ndarray, x: np.ndarray, target: np.ndarray, r: np.ndarray):
    """Per row, is its residual ``r`` within :data:`~hqp.numerics.RESIDUAL_ROUNDINGS` of the
    row's own rounding ``eps · (|a|·|ẏ| + |t|)`` (the rounding of ``ẏ``, not a residual)?"""
    rounding = np.finfo(float).eps * (np.abs(A) @ np.abs(x) + np.abs(target))
    return np.abs(r) <= RESIDUAL_ROUNDINGS * rounding


def outside_beyond_rounding(A: np.ndarray, x: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Per row, is its exact interval residual ``w`` (:func:`exact_interval_residuals` at
    ``x``) beyond the row's own rounding ``eps · |a|·|ẏ|``? Such a row lies outside its bounds
    for the answer itself, not for the rounding of ``ẏ``."""
    return np.abs(w) > np.finfo(float).eps * (np.abs(A) @ np.abs(x))


def level_value_difference(A, a, b, lower, upper) -> float:
    """``‖w(a)‖² − ‖w(b)‖²`` for the interval residuals ``w`` of rows ``A``, to ~2⁻¹⁰⁶ of the
    values: residuals in double-double (:func:`double_double_residuals`) and their squares'
    terms summed at once (:func:`math.fsum`). Each level value rounded to double first sees a
    difference only to its last place: 1.1e-20 at a value of 0.22, which decided a lower level
    (fuzz ``scaled`` 1245004519)."""
    ta, tb = _square_terms(A, a, lower, upper), _square_terms(A, b, lower, upper)
    if not (np.all(np.isfinite(ta)) and np.all(np.isfinite(tb))):  # squares beyond doubles
        wa = exact_interval_residuals(A, a, lower, upper)
        wb = exact_interval_residuals(A, b, lower, upper)
        with np.errstate(over="ignore", invalid="ignore"):
            return float(wa @ wa) - float(wb @ wb)
    return math.fsum([*ta.tolist(), *(-tb).tolist()])


def _square_terms(A, x, lower, upper) -> np.ndarray:
    """The terms whose exact sum is ``Σ w_i²`` to double-double accuracy (w = hi + lo)."""
    finite_lo, finite_up = np.isfinite(lower), np.isfinite(upper)
    b_hi, b_lo = double_double_residuals(A, x, np.where(finite_lo, lower, 0.0))
    a_hi, a_lo = double_double_residuals(A, x, np.where(finite_up, upper, 0.0))
    below = finite_lo & (b_hi < 0)
    above = finite_up & (a_hi > 0) & ~below
    hi = np.where(below, b_hi, np.where(above, a_hi, 0.0))
    lo = np.where(below, b_lo, np.where(above, a_lo, 0.0))
    h_hi, h_lo = _split(hi)
    with np.errstate(over="ignore", invalid="ignore"):
        square = hi * hi  # and its exact rounding error (Dekker's product)
        error = ((h_hi * h_hi - square) + 2.0 * h_hi * h_lo) + h_lo * h_lo
        return np.concatenate([square, error, 2.0 * hi * lo, lo * lo])


def double_double_residuals(A: np.ndarray, x: np.ndarray, b: np.ndarray):
    """``A x − b`` as ``(hi, lo)``: ``hi`` correctly rounded, ``lo`` the rounding of what is
    left, so ``hi + lo`` carries the exact residual to ~2⁻¹⁰⁶ relative (for
    :mod:`hqp.free_gradient`, where ``A x − b`` is large and its rounding is not)."""
    terms = _product_terms(A, x)
    hi = np.empty(A.shape[0])
    lo = np.empty(A.shape[0])
    for i, row in enumerate(terms):
        row = [*row, -float(b[i])]
        hi[i] = math.fsum(row)
        lo[i] = math.fsum([*row, -hi[i]])
    return hi, lo


def accurate_transpose_products(pairs, small: np.ndarray) -> np.ndarray:
    """``Σ_k A_kᵀ v_k + small`` for ``pairs = [(A_k, v_k), ...]``, each entry correctly rounded
    but for ``small`` (added in double: the small part, e.g. ``Aᵀ lo`` of a double-double
    vector); every product ``A_ij v_i`` enters the sum error-free."""
    terms = np.hstack([_product_terms(A.T, v) for A, v in pairs])
    return np.array([math.fsum([*terms[j], float(small[j])]) for j in range(terms.shape[0])])


def _product_terms(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Per row of ``A``, the terms ``A_ij x_j`` and their rounding errors, side by side
    (row ``i``'s exact dot product with ``x`` is the exact sum of row ``i``)."""
    P = A * x[None, :]
    a_hi, a_lo = _split(A)
    x_hi, x_lo = _split(x)
    err = ((a_hi * x_hi[None, :] - P) + a_hi * x_lo[None, :] + a_lo * x_hi[None, :]) + (
        a_lo * x_lo[None, :]
    )
    return np.hstack([P, err])


def _split(a: np.ndarray):
    c = _SPLIT * a
    hi = c - (c - a)
    return hi, a - hi
