"""The closed-form step of one kernel level, with its factorization kept across solves
(docs/performance.md, "Kernel driver (issue 9f)").

A level's closed form is the damped minimum-norm least squares ``min ‖J_E (x + Z u) − b‖² +
μ‖u‖²`` of its equality and ``l = u`` rows ``E`` in the locked nullspace ``Z``
(:func:`hqp._linalg.min_norm_lstsq`), and its new nullspace ``Z_c = Z Q₂``. Everything except
the right-hand side ``b − J_E x`` — the pivoted QR of the unit rows, the Householder QR of the
weighted (damped) system, ``Z_c`` and the count of dropped directions — depends only on the
rows ``J_E`` and on ``Z``. The memo keeps them per level; when a later solve of the same
structure meets the same rows and the same ``Z`` bit for bit (a constant task at the top of a
hierarchy, such as the coordination constraint ``[I₆ 0] ẏ = v`` of a two-solve step, whose
target changes but whose rows do not), the kept factors are applied to the new right-hand side.

The factor/apply split below performs the floating-point operations of
:func:`~hqp._linalg.min_norm_lstsq` and :func:`~hqp._linalg.full_rank_lstsq` in the same order
(the Householder updates of the right-hand side only read the reflectors), so a reused step is
bit-identical to a recomputed one.

Memo layout, for ``L`` levels, ``M`` rows and ``n`` variables, in one float and one int buffer
(:func:`memo_sizes`): per level the rows ``J_E`` it was built from, ``Z`` (n × r), ``Z_c``,
``Q₁`` (r × k), ``R`` (k × m), the row norms, the Householder vectors / factors of the damped
system; ints: the pivot order and ``(valid, r, k, mode, dropped, m, r − k, reuses)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _jit_cache
from ._active_set import _row_dot, _row_norm, _rows_times
from ._linalg import (
    _reflect,
    back_substitution,
    dropped_directions,
    forward_substitution_transposed,
    heaviest_first,
    kept_pivot_ratio,
    pivoted_qr,
)

#: Per-level integer fields of the memo.
VALID, R_COLS, RANK, MODE, DROPPED, ROWS, NULL_COLS, HITS = range(8)
N_INTS = 8
#: ``MODE``: no row space, exact triangular solve, Householder least squares.
ZERO, TRIANGULAR, LEAST_SQUARES = 0, 1, 2


@njit(cache=True)
def memo_sizes(M, n, L):  # pragma: no cover - compiled
    """``(float entries, int entries)`` of a memo for ``L`` levels, ``M`` rows, ``n`` columns."""
    nn = n * n
    floats = M * n + L * (4 * nn + n * M + M + (M + n) * n + n)
    ints = L * (M + N_INTS)
    return floats, ints


@njit(cache=True)
def _views(mf, mi, M, n, L):  # pragma: no cover - compiled
    nn = n * n
    o = 0
    mJ = mf[o : o + M * n].reshape((M, n))
    o += M * n
    mZ = mf[o : o + L * nn].reshape((L, n, n))
    o += L * nn
    mZc = mf[o : o + L * nn].reshape((L, n, n))
    o += L * nn
    mQ1 = mf[o : o + L * nn].reshape((L, n, n))
    o += L * nn
    mA = mf[o : o + L * nn].reshape((L, n, n))
    o += L * nn
    mR = mf[o : o + L * n * M].reshape((L, n, M))
    o += L * n * M
    mnorm = mf[o : o + L * M].reshape((L, M))
    o += L * M
    mV = mf[o : o + L * (M + n) * n].reshape((L, M + n, n))
    o += L * (M + n) * n
    mbt = mf[o : o + L * n].reshape((L, n))
    mperm = mi[: L * M].reshape((L, M))
    mint = mi[L * M : L * (M + N_INTS)].reshape((L, N_INTS))
    return mJ, mZ, mZc, mQ1, mA, mR, mnorm, mV, mbt, mperm, mint


@njit(cache=True)
def _householder(Lm, V, bt):  # pragma: no cover - compiled
    """The factorization half of :func:`hqp._linalg.full_rank_lstsq`: ``Lm`` is overwritten by
    its triangular factor, reflector ``j`` kept in ``V[j:, j]`` with ``bt[j]`` (0: none)."""
    m, k = Lm.shape
    for j in range(k):
        bt[j] = 0.0
        nrm = 0.0
        for i in range(j, m):
            nrm += Lm[i, j] * Lm[i, j]
        nrm = np.sqrt(nrm)
        if nrm == 0.0:
            continue
        alpha = -nrm if Lm[j, j] >= 0.0 else nrm
        for i in range(j, m):
            V[i, j] = Lm[i, j]
        V[j, j] -= alpha
        vn2 = 0.0
        for i in range(j, m):
            vn2 += V[i, j] * V[i, j]
        if vn2 == 0.0:
            continue
        b = 2.0 / vn2
        bt[j] = b
        _reflect(V, j, b, Lm, j, k, m)  # columns j … k − 1 (four per pass: the same numbers)


@njit(cache=True)
def _householder_solve(Lm, V, bt, c, m, k):  # pragma: no cover - compiled
    """The solve half: reflectors on ``c`` (m entries, overwritten), then back substitution."""
    for j in range(k):
        b = bt[j]
        if b == 0.0:
            continue
        d = 0.0
        for i in range(j, m):
            d += V[i, j] * c[i]
        d *= b
        for i in range(j, m):
            c[i] -= d * V[i, j]
    return back_substitution(Lm, c, k)


@njit(cache=True)
def _same(J, mJ, rows, Z, mZ_k, r_kept):  # pragma: no cover - compiled
    """The level's rows and ``Z`` are those the kept factors were built from, bit for bit."""
    n, r = Z.shape
    if r != r_kept:
        return False
    for t in range(rows.size):
        i = rows[t]
        for c in range(n):
            if J[i, c] != mJ[i, c]:
                return False
    for i in range(n):
        for c in range(r):
            if Z[i, c] != mZ_k[i, c]:
                return False
    return True


@njit(cache=True)
def _factor(J, rows, Z, mu, tols, k_lev, views):  # pragma: no cover - compiled
    """Factor level ``k_lev``'s rows ``J[rows] Z`` into the memo (as min_norm_lstsq would)."""
    mJ, mZ, mZc, mQ1, mA, mR, mnorm, mV, mbt, mperm, mint = views
    m = rows.size
    n, r = Z.shape
    JZ = _rows_times(J, rows, Z)
    for t in range(m):
        i = rows[t]
        nrm = _row_norm(J, i)
        mnorm[k_lev, t] = nrm if nrm > 0.0 else 1.0  # a zero row: nothing to decide
        mJ[i] = J[i]
    Mu = JZ.copy()
    for t in range(m):
        for j in range(r):
            Mu[t, j] = JZ[t, j] / mnorm[k_lev, t]
    Q, R, perm, kq = pivoted_qr(Mu.T.copy(), tols[0])
    mode = ZERO
    if kq > 0:
        mode = TRIANGULAR if (mu == 0.0 and kq == m) else LEAST_SQUARES
    if mode == LEAST_SQUARES:
        extra = kq if mu > 0.0 else 0
        Lm = np.zeros((m + extra, kq))
        order = heaviest_first(mnorm[k_lev], perm, m)
        for i in range(m):
            w = mnorm[k_lev, perm[order[i]]]
            for j in range(kq):
                Lm[i, j] = w * R[j, order[i]]
        perm = perm[order]  # the weighted rows' order, which the right-hand side follows
        sq = np.sqrt(mu)
        for j in range(extra):
            Lm[m + j, j] = sq
        _householder(Lm, mV[k_lev], mbt[k_lev])
        mA[k_lev, :kq, :kq] = Lm[:kq, :kq]
    dropped = 0
    if kq < min(m, r):  # counted only if the closed form is kept
        size = 0.0
        for t in range(m):
            for j in range(r):
                size += Mu[t, j] * Mu[t, j]
        # every singular value ≤ ‖·‖_F: at or below roundoff_tol none can be counted
        if np.sqrt(size) > tols[3]:
            dropped = dropped_directions(Mu, tols[0], tols[3])
    Zc = Z @ np.ascontiguousarray(Q[:, kq:])
    mZ[k_lev, :, :r] = Z
    mZc[k_lev, :, : r - kq] = Zc
    mQ1[k_lev, :r, :kq] = Q[:, :kq]
    mR[k_lev, :kq, :m] = R[:, :m]
    mperm[k_lev, :m] = perm[:m]
    info = mint[k_lev]
    info[R_COLS] = r
    info[RANK] = kq
    info[MODE] = mode
    info[DROPPED] = dropped
    info[ROWS] = m
    info[NULL_COLS] = r - kq
    info[VALID] = 1


@njit(cache=True)
def closed_form_step(J, lo, rows, x, Z, mu, tols, k_lev, mf, mi, use_memo):  # pragma: no cover
    """``(x + Z u, Z_c, dropped, ratio)`` of level ``k_lev``'s closed form on ``rows`` (their
    targets ``lo``), from the kept factors when they were built from the same rows and ``Z``;
    ``ratio`` is the unit rows' :func:`hqp._linalg.kept_pivot_ratio`."""
    M, n = J.shape
    L = mi.size // (M + N_INTS)
    views = _views(mf, mi, M, n, L)
    mJ, mZ, mZc, mQ1, mA, mR, mnorm, mV, mbt, mperm, mint = views
    info = mint[k_lev]
    if not (use_memo and info[VALID] == 1 and _same(J, mJ, rows, Z, mZ[k_lev], info[R_COLS])):
        info[VALID] = 0
        _factor(J, rows, Z, mu, tols, k_lev, views)
    else:
        info[HITS] += 1
    m, r, kq, mode = rows.size, Z.shape[1], info[RANK], info[MODE]
    y = np.zeros(0)
    if mode == TRIANGULAR:
        bp = np.empty(m)
        for i in range(m):
            p = mperm[k_lev, i]
            bp[i] = (lo[rows[p]] - _row_dot(J, rows[p], x)) / mnorm[k_lev, p]
        y = forward_substitution_transposed(mR[k_lev], bp, kq)
    elif mode == LEAST_SQUARES:
        extra = kq if mu > 0.0 else 0
        c = np.zeros(m + extra)
        for i in range(m):
            p = mperm[k_lev, i]
            c[i] = lo[rows[p]] - _row_dot(J, rows[p], x)
        y = _householder_solve(mA[k_lev], mV[k_lev], mbt[k_lev], c, m + extra, kq)
    cand = x.copy()
    if mode != ZERO:
        Q1 = mQ1[k_lev]
        u = np.zeros(r)
        for i in range(r):
            s = 0.0
            for j in range(kq):
                s += Q1[i, j] * y[j]
            u[i] = s
        cand = x + Z @ u
    Zc = mZc[k_lev, :, : info[NULL_COLS]].copy()  # C order, owned: the memo changes later
    return cand, Zc, info[DROPPED], kept_pivot_ratio(mR[k_lev], kq)


def reuses(mi: np.ndarray, levels: int) -> int:
    """Level steps a memo of ``levels`` levels answered from kept factors (tests, reports)."""
    info = mi[mi.size - levels * N_INTS :].reshape(levels, N_INTS)
    return int(info[:, HITS].sum())


# numba does not see changes in the other kernel files: hqp/_jit_cache.py
_jit_cache.guard(memo_sizes)
