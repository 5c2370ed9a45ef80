"""Exactly rounded residuals: ``A x − b`` with every product error-free (Dekker's splitting)
and the sum correctly rounded (:func:`math.fsum`), for the refinement (:mod:`hqp.refine`) and
the comparisons of its candidates (:mod:`hqp.level_order`)."""

from __future__ import annotations

import math

import numpy as np

_SPLIT = 134217729.0  # 2**27 + 1: Dekker's splitting of a double into two 26-bit halves
#: Entries beyond this overflow Dekker's splitting; such rows keep the plain residual.
_SPLIT_LIMIT = 1e150


def exact_residuals(A: np.ndarray, x: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``A x − b``, each entry correctly rounded (plain arithmetic if an entry is huge)."""
    if A.size == 0:
        return -b.astype(float)
    if np.abs(A).max() > _SPLIT_LIMIT or np.abs(x).max(initial=0.0) > _SPLIT_LIMIT:
        return A @ x - b
    P = A * x[None, :]
    a_hi, a_lo = _split(A)
    x_hi, x_lo = _split(x)
    err = ((a_hi * x_hi[None, :] - P) + a_hi * x_lo[None, :] + a_lo * x_hi[None, :]) + (
        a_lo * x_lo[None, :]
    )
    return np.array(
        [math.fsum([*P[i], *err[i], -float(b[i])]) for i in range(A.shape[0])], dtype=float
    )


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


def _split(a: np.ndarray):
    c = _SPLIT * a
    hi = c - (c - a)
    return hi, a - hi
