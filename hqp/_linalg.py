"""Small dense factorizations compiled with numba for the fast cascade (docs/performance.md).

Every matrix the cascade factorizes is tiny (≤ 13 + m columns for a UVMS): at that size a LAPACK
call costs more in dispatch and workspace queries than in flops, so the kernel uses hand-written
Householder QR with column pivoting, whose pivots reveal the numerical rank as the reference's
SVD does (a pivot ``|R_jj|`` at or below ``rank_tol · max(1, |R_00|)`` counts as zero;
docs/cascade.md).

Notation: ``M`` is ``m × p``; ``M Π = Q R`` with ``Π`` the column permutation ``perm``, ``Q``
orthogonal ``m × m`` (returned whole, so that ``Q[:, k:]`` is an orthonormal basis of the
complement of the column space) and ``R`` upper trapezoidal; ``k`` is the numerical rank.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _jit_cache


@njit(cache=True)
def _column_norms(A, j, c, m):  # pragma: no cover - compiled
    """``Σ_{i ≥ j} A[i, c + t]²`` for ``t = 0 … 3``, each summed down the rows in order."""
    s0 = s1 = s2 = s3 = 0.0
    for i in range(j, m):
        a0, a1, a2, a3 = A[i, c], A[i, c + 1], A[i, c + 2], A[i, c + 3]
        s0 += a0 * a0
        s1 += a1 * a1
        s2 += a2 * a2
        s3 += a3 * a3
    return s0, s1, s2, s3


@njit(cache=True)
def _reflect(V, j, b, X, c0, c1, m):  # pragma: no cover - compiled
    """Reflector ``j`` (``V[j:, j]``, factor ``b``) on the columns ``c0 … c1 − 1`` of ``X``:
    ``d = b·(V[j:, j] · X[j:, c])``, ``X[j:, c] −= d V[j:, j]``, each column's sum down the rows
    in order. Four columns share a pass: four independent sums instead of one dependent chain
    (the same operations per column, so the same numbers, ~2× faster at 13 rows)."""
    c = c0
    while c + 4 <= c1:
        d0 = d1 = d2 = d3 = 0.0
        for i in range(j, m):
            v = V[i, j]
            d0 += v * X[i, c]
            d1 += v * X[i, c + 1]
            d2 += v * X[i, c + 2]
            d3 += v * X[i, c + 3]
        d0 *= b
        d1 *= b
        d2 *= b
        d3 *= b
        for i in range(j, m):
            v = V[i, j]
            X[i, c] -= d0 * v
            X[i, c + 1] -= d1 * v
            X[i, c + 2] -= d2 * v
            X[i, c + 3] -= d3 * v
        c += 4
    while c < c1:
        d = 0.0
        for i in range(j, m):
            d += V[i, j] * X[i, c]
        d *= b
        for i in range(j, m):
            X[i, c] -= d * V[i, j]
        c += 1


@njit(cache=True)
def pivoted_qr(M, rank_tol):  # pragma: no cover - compiled
    """``M Π = Q R`` (Householder, column pivoting). Returns ``(Q, R, perm, k)``.

    ``R`` is ``k × p`` (rows beyond the rank dropped), in the pivoted column order.

    The operations of the textbook loops (:func:`pivoted_qr_readable`, one column at a time),
    four columns per pass over the rows (:func:`_reflect`, :func:`_column_norms`); forming
    ``Q = H_0 … H_{k-1}`` skips the columns ``c < j`` on which reflector ``j`` acts on exact
    zeros of the identity (its rows ``≥ j`` there stay ``+0``). Tested bit for bit against the
    readable function (tests/test_linalg_loops.py).
    """
    m, p = M.shape
    A = M.copy()
    perm = np.arange(p)
    kmax = min(m, p)
    V = np.zeros((m, kmax))
    beta = np.zeros(kmax)
    scale = 1.0
    k = 0
    for j in range(kmax):
        best, best_norm = j, -1.0
        c = j
        while c < p:
            if c + 4 <= p:
                sums = _column_norms(A, j, c, m)
                width = 4
            else:
                s = 0.0
                for i in range(j, m):
                    s += A[i, c] * A[i, c]
                sums = (s, 0.0, 0.0, 0.0)
                width = 1
            for t in range(width):
                if sums[t] > best_norm:
                    best, best_norm = c + t, sums[t]
            c += width
        cn = np.sqrt(best_norm)
        if j == 0:
            scale = max(1.0, cn)
        if cn <= rank_tol * scale:
            break
        if best != j:
            for i in range(m):
                A[i, j], A[i, best] = A[i, best], A[i, j]
            perm[j], perm[best] = perm[best], perm[j]
        alpha = -cn if A[j, j] >= 0.0 else cn
        vn2 = 0.0
        for i in range(j, m):
            V[i, j] = A[i, j]
        V[j, j] -= alpha
        for i in range(j, m):
            vn2 += V[i, j] * V[i, j]
        if vn2 > 0.0:
            beta[j] = 2.0 / vn2
            _reflect(V, j, beta[j], A, j + 1, p, m)
        A[j, j] = alpha
        for i in range(j + 1, m):
            A[i, j] = 0.0
        k = j + 1
    Q = np.eye(m)
    for j in range(k - 1, -1, -1):  # Q = H_0 H_1 … H_{k-1}
        if beta[j] != 0.0:
            _reflect(V, j, beta[j], Q, j, m, m)
    R = np.zeros((k, p))
    for i in range(k):
        for c in range(i, p):
            R[i, c] = A[i, c]
    return Q, R, perm, k


def pivoted_qr_readable(M, rank_tol):
    """:func:`pivoted_qr` written one column at a time (the textbook loops; plain Python, the
    reference of the compiled function's interchanged loops: tests/test_linalg_loops.py)."""
    m, p = M.shape
    A = M.copy()
    perm = np.arange(p)
    kmax = min(m, p)
    V = np.zeros((m, kmax))
    beta = np.zeros(kmax)
    scale = 1.0
    k = 0
    for j in range(kmax):
        best, best_norm = j, -1.0
        for c in range(j, p):
            s = 0.0
            for i in range(j, m):
                s += A[i, c] * A[i, c]
            if s > best_norm:
                best, best_norm = c, s
        cn = np.sqrt(best_norm)
        if j == 0:
            scale = max(1.0, cn)
        if cn <= rank_tol * scale:
            break
        if best != j:
            A[:, [j, best]] = A[:, [best, j]]
            perm[j], perm[best] = perm[best], perm[j]
        alpha = -cn if A[j, j] >= 0.0 else cn
        V[j:, j] = A[j:, j]
        V[j, j] -= alpha
        vn2 = 0.0
        for i in range(j, m):
            vn2 += V[i, j] * V[i, j]
        if vn2 > 0.0:
            beta[j] = 2.0 / vn2
            for c in range(j + 1, p):
                d = 0.0
                for i in range(j, m):
                    d += V[i, j] * A[i, c]
                d *= beta[j]
                for i in range(j, m):
                    A[i, c] -= d * V[i, j]
        A[j, j] = alpha
        A[j + 1 :, j] = 0.0
        k = j + 1
    Q = np.eye(m)
    for j in range(k - 1, -1, -1):
        if beta[j] == 0.0:
            continue
        for c in range(m):
            d = 0.0
            for i in range(j, m):
                d += V[i, j] * Q[i, c]
            d *= beta[j]
            for i in range(j, m):
                Q[i, c] -= d * V[i, j]
    return Q, np.triu(A[:k]), perm, k


@njit(cache=True)
def kept_pivot_ratio(R, k):  # pragma: no cover - compiled
    """``|R_{k−1,k−1}| / max(1, |R₀₀|)`` of a pivoted QR of unit rows kept to rank ``k``: the
    smallest kept direction relative to the rows' scale, a cheap estimate of ``1/κ`` of the
    solve those rows make (1 when none is kept: nothing to amplify; the kernel's hand-over
    test, docs/numerics.md §5a)."""
    if k == 0:
        return 1.0
    return abs(R[k - 1, k - 1]) / max(1.0, abs(R[0, 0]))


@njit(cache=True)
def dropped_directions(M, rank_tol, roundoff_tol):  # pragma: no cover - compiled
    """Singular values of ``M`` in ``(roundoff_tol, rank_tol] · max(1, σ_max)``: directions a
    rank decision treats as zero that are not plain round-off (``Solution.dropped``, as the
    reference's ``_rank``). Called only when a factorization came out rank-deficient."""
    if M.shape[0] == 0 or M.shape[1] == 0:
        return 0
    s = np.linalg.svd(np.ascontiguousarray(M))[1]  # numba: no compute_uv
    ref = max(1.0, s[0])
    count = 0
    for v in s:
        if roundoff_tol * ref < v <= rank_tol * ref:
            count += 1
    return count


@njit(cache=True)
def full_rank_lstsq(L, b):  # pragma: no cover - compiled
    """``argmin ‖L y − b‖`` for ``L`` (m × k, m ≥ k) of full column rank (Householder QR)."""
    m, k = L.shape
    A = L.copy()
    c = b.copy()
    for j in range(k):
        nrm = 0.0
        for i in range(j, m):
            nrm += A[i, j] * A[i, j]
        nrm = np.sqrt(nrm)
        if nrm == 0.0:
            continue
        alpha = -nrm if A[j, j] >= 0.0 else nrm
        v = np.zeros(m - j)
        for i in range(j, m):
            v[i - j] = A[i, j]
        v[0] -= alpha
        vn2 = 0.0
        for i in range(m - j):
            vn2 += v[i] * v[i]
        if vn2 == 0.0:
            continue
        bt = 2.0 / vn2
        for col in range(j, k):
            d = 0.0
            for i in range(j, m):
                d += v[i - j] * A[i, col]
            d *= bt
            for i in range(j, m):
                A[i, col] -= d * v[i - j]
        d = 0.0
        for i in range(j, m):
            d += v[i - j] * c[i]
        d *= bt
        for i in range(j, m):
            c[i] -= d * v[i - j]
    return back_substitution(A, c, k)


@njit(cache=True)
def min_norm_lstsq(M, b, mu, rank_tol, norms):  # pragma: no cover - compiled
    """Minimum-norm ``argmin ‖M u − b‖² + μ‖u‖²`` on the numerical row space of ``M``.

    The rank is decided on the rows divided by ``norms`` (the norms of the rows ``M`` was
    projected from: scale never enters a rank decision, docs/numerics.md §1). With
    ``(M/norms)ᵀ Π = Q R`` (rank ``k``) the row space is ``span(Q₁)`` and ``u = Q₁ y``:

    * independent rows (``k`` = rows) and ``μ = 0``: ``Rᵀ y = Πᵀ(b/norms)``, the exact solve,
      whatever the rows' weights (as the reference's closed form);
    * otherwise the weighted (augmented, if ``μ > 0``) full-rank least squares
      ``[diag(norms) Rᵀ; √μ I] y ≈ [Πᵀ b; 0]`` — Tikhonov ``σ/(σ² + μ)`` on every kept singular
      value of the rows with their own norms.

    Returns ``(u, Q, k)``: ``Q[:, k:]`` is an orthonormal basis of the nullspace of ``M``.
    """
    m, q = M.shape
    Mu = M.copy()
    for i in range(m):
        for j in range(q):
            Mu[i, j] = M[i, j] / norms[i]
    Q, R, perm, k = pivoted_qr(Mu.T.copy(), rank_tol)
    u = np.zeros(q)
    if k == 0:
        return u, Q, k
    if mu == 0.0 and k == m:
        bp = np.empty(m)
        for i in range(m):
            bp[i] = b[perm[i]] / norms[perm[i]]
        y = forward_substitution_transposed(R, bp, k)
    else:
        extra = k if mu > 0.0 else 0
        L = np.zeros((m + extra, k))
        rhs = np.zeros(m + extra)
        order = heaviest_first(norms, perm, m)
        for i in range(m):
            w = norms[perm[order[i]]]
            for j in range(k):
                L[i, j] = w * R[j, order[i]]
            rhs[i] = b[perm[order[i]]]
        sq = np.sqrt(mu)
        for j in range(extra):
            L[m + j, j] = sq
        y = full_rank_lstsq(L, rhs)
    for i in range(q):
        s = 0.0
        for j in range(k):
            s += Q[i, j] * y[j]
        u[i] = s
    return u, Q, k


@njit(cache=True)
def heaviest_first(norms, perm, m):  # pragma: no cover - compiled
    """The order of the weighted rows ``norms[perm[i]] · Rᵀ[i]`` by decreasing weight (stable):
    Householder QR is row-wise backward stable on rows sorted so (Cox & Higham, as
    :func:`hqp.lsi.graded_lstsq`). In the pivot order instead, a row of norm 3.2e5 after rows
    of norm 0.11 and 3.2e-3 blurred them by ``eps`` of its own size, and with a residual of
    0.24 on them the step along the direction only they fix was 1e-8 off (fuzz ``scaled``
    1244003733, the kernel: level 1 1.6e-7 relative high)."""
    w = np.empty(m)
    for i in range(m):
        w[i] = -norms[perm[i]]
    return np.argsort(w, kind="mergesort")


@njit(cache=True)
def forward_substitution_transposed(R, c, k):  # pragma: no cover - compiled
    """Solve ``R[:k, :k]ᵀ y = c[:k]`` (``R`` upper triangular)."""
    y = np.zeros(k)
    for i in range(k):
        s = c[i]
        for j in range(i):
            s -= R[j, i] * y[j]
        y[i] = s / R[i, i]
    return y


@njit(cache=True)
def back_substitution(R, c, k):  # pragma: no cover - compiled
    """Solve ``R[:k, :k] y = c[:k]`` (``R`` upper triangular); an exactly zero pivot (a
    reflector skipped on a zero column) gives ``y_i = 0``."""
    y = np.zeros(k)
    for i in range(k - 1, -1, -1):
        s = c[i]
        for j in range(i + 1, k):
            s -= R[i, j] * y[j]
        y[i] = s / R[i, i] if R[i, i] != 0.0 else 0.0
    return y


# numba does not see changes in the other kernel files: hqp/_jit_cache.py
_jit_cache.guard(pivoted_qr)


@njit(cache=True)
def row_rounding(J, x):  # pragma: no cover - compiled
    """``max_i eps · |J_i|·|x|``: how far rounding ``x`` to double can move a row's value (the
    kernel's hand-over test, docs/numerics.md §5a; a loop, no temporary arrays)."""
    worst = 0.0
    for i in range(J.shape[0]):
        s = 0.0
        for j in range(J.shape[1]):
            s += abs(J[i, j]) * abs(x[j])
        worst = max(worst, s)
    return worst * 2.220446049250313e-16
