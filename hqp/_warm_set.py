"""The kept working set of a kernel level: cleaning it, and when its answer is the cold one
(hqp/_kernel.py, docs/performance.md).

A certified working set proves that its point is *an* optimum of the level. With damping
(``μ > 0``, levels with equality rows) or in the final minimum-norm stage the level objective is
strictly convex, so it is *the* optimum. A level without damping (``μ = 0``: inequality rows
only, or an undamped solver) can have a whole face of optima; the cold path then stops at the
point of that face the primal active set reaches from the level's start (the reference's
closest-point step), and another working set certified on the same face can name another point.
In an undamped solver that does not change the answer (every level locks the same optimal
slacks wherever it stops, and the final minimum-norm stage is unique); in a damped one the
levels below measure ``μ‖Δẏ‖²`` from that point — measured: 4.8e-7 in ``ẏ`` on a coordination
stack whose inequality level has zero optimal slack. So in a damped solver a warm answer of
such a level is accepted when the face is a point
(:func:`unique_optimum`: the least-squares rows of its working set have full column rank in the
locked nullspace ``Z`` — every other optimum ``y + Z d`` keeps the optimal slacks, hence
``J_S Z d = 0``) or when it is certified to be the face's point closest to the level's start
(:func:`closest_point`); otherwise the level takes the cold path.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _jit_cache
from ._active_set import _norm, _row_norm, _rows_times, _tol
from ._linalg import back_substitution, pivoted_qr


@njit(cache=True)
def _warm_guess(
    lo, up, kind, a, b, gidx, ng, glo, gup, side_store, gside_row, side, gs
):  # pragma: no cover - compiled
    """The previous step's working set, cleaned of sides that have no finite bound now."""
    for i in range(a, b):
        s = side_store[i]
        if kind[i] != 2 or (s < 0 and not np.isfinite(lo[i])) or (s > 0 and not np.isfinite(up[i])):
            s = 0
        side[i - a] = s
    for t in range(ng):
        i = gidx[t]
        s = gside_row[i]
        if (s < 0 and not np.isfinite(glo[i])) or (s > 0 and not np.isfinite(gup[i])):
            s = 0
        gs[t] = s


@njit(cache=True)
def unique_optimum(J, kind, a, b, side, Z, rank_tol):  # pragma: no cover - compiled
    """Whether the working set's least-squares rows ``J_S Z`` (equality, ``l = u`` and
    outside-piece rows of level rows ``a:b``) have full column rank (rank on unit rows, as
    every rank decision of the kernel)."""
    r = Z.shape[1]
    rows = np.empty(b - a, dtype=np.int64)
    m = 0
    for i in range(a, b):
        if kind[i] <= 1 or (kind[i] == 2 and side[i - a] != 0):
            rows[m] = i
            m += 1
    if m < r:
        return False
    B = _rows_times(J, rows[:m], Z)
    for t in range(m):
        nrm = _row_norm(J, rows[t])
        if nrm > 0.0:
            B[t] /= nrm
    return pivoted_qr(B.T.copy(), rank_tol)[3] == r


@njit(cache=True)
def closest_point(J, lo, up, kind, a, b, side, y, z, Z, GZ, gidx, gs, tols):  # pragma: no cover
    """Whether ``y = x + Z z`` is the point of the level's optimal face closest to the start
    ``x`` — the cold path's point — by the KKT conditions of ``min ½‖z‖²`` over that face:
    ``z = Aᵀγ`` on the working set's rows ``A`` (least-squares rows ``J_i Z``, held locks
    ``G_t Z``), with ``γ_i ≤ 0`` on rows held at an upper bound with zero slack and on locks held
    at their upper side, ``γ_i ≥ 0`` at a lower one (rows with a non-zero optimal slack are
    equalities of the face: any sign, and a dependent one adds nothing). Dependent signed rows
    (their γ not unique) are not certified."""
    r = Z.shape[1]
    feas_tol, dual_tol, active_tol = tols[1], tols[2], tols[4]
    rows = np.empty(b - a + gidx.size, dtype=np.int64)
    sign = np.zeros(b - a + gidx.size, dtype=np.int64)
    p = 0
    yn = _norm(y)
    for i in range(a, b):
        s = side[i - a]
        if kind[i] <= 1 or (kind[i] == 2 and s != 0):
            rows[p] = i
            if kind[i] == 2:
                v = 0.0
                for c in range(J.shape[1]):
                    v += J[i, c] * y[c]
                w = v - up[i] if s > 0 else v - lo[i]
                if abs(w) <= _tol(active_tol, J, i, yn):
                    sign[p] = -s  # upper (s = +1): γ ≤ 0; lower: γ ≥ 0
            p += 1
    first_lock = p
    for t in range(gs.size):
        if gs[t] != 0:
            rows[p] = t
            sign[p] = -gs[t]
            p += 1
    if p == 0:
        return _abs_max(z) <= feas_tol  # nothing held: only the start itself
    At = np.empty((r, p))
    for q in range(p):
        for c in range(r):
            if q < first_lock:
                s = 0.0
                for t in range(J.shape[1]):
                    s += J[rows[q], t] * Z[t, c]
                At[c, q] = s
            else:
                At[c, q] = GZ[rows[q], c]
    return _coefficients(At, z, sign[:p], tols[0], dual_tol)


@njit(cache=True)
def _abs_max(v):  # pragma: no cover - compiled
    """``max |v_i|``, 0 for an empty ``v`` (no freedom left, or every held row dependent)."""
    big = 0.0
    for x in v:
        big = max(big, abs(x))
    return big


@njit(cache=True)
def _coefficients(At, z, sign, rank_tol, tol):  # pragma: no cover - compiled
    """Whether ``z = Aᵀγ`` with ``γ_j · sign_j ≥ 0`` (to ``tol``) on the signed columns:
    Gram–Schmidt QR of the columns of ``Aᵀ`` (twice, for orthogonality), unsigned columns first
    and skipped when dependent, a dependent signed column not certified (γ not unique), ``z``
    in their span to ``tol · (1 + |z|∞)``."""
    r, p = At.shape
    Q1 = np.empty((r, p))
    R = np.zeros((p, p))
    order = np.empty(p, dtype=np.int64)
    kept = 0
    for signed in (False, True):
        for j in range(p):
            if (sign[j] != 0) != signed:
                continue
            v = At[:, j].copy()
            R[:, kept] = 0.0
            for _ in range(2):
                for q in range(kept):
                    d = 0.0
                    for c in range(r):
                        d += Q1[c, q] * v[c]
                    R[q, kept] += d
                    for c in range(r):
                        v[c] -= d * Q1[c, q]
            nrm = np.sqrt(np.sum(v**2))
            if nrm <= rank_tol * max(1.0, np.sqrt(np.sum(At[:, j] ** 2))):
                if signed:
                    return False
                continue
            R[kept, kept] = nrm
            Q1[:, kept] = v / nrm
            order[kept] = j
            kept += 1
    Qk = np.ascontiguousarray(Q1[:, :kept])
    d = Qk.T @ z
    if _abs_max(z - Qk @ d) > tol * (1.0 + _abs_max(z)):
        return False
    g = back_substitution(R, d, kept)
    big = 1.0 + _abs_max(g)
    for t in range(kept):
        if g[t] * sign[order[t]] < -tol * big:
            return False
    return True


# numba does not see changes in the other kernel files: hqp/_jit_cache.py
_jit_cache.guard(_warm_guess)
