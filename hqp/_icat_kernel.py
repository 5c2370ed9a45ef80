"""Compiled iCAT step for :mod:`hqp.icat_fast` (module-level so that numba's on-disk cache
applies; imported on first use so that ``import hqp`` stays light).

One file on purpose: numba re-validates a cached function against its own source file only
(hqp/_jit_cache.py), and every compiled function of the iCAT step lives here.

The step is docs/icat.md's, rearranged exactly (docs/performance.md, "Fast iCAT"):

* a level whose activations are all zero leaves ``(Q, ρ)`` unchanged and is skipped; inside a
  level, zero-activation rows are dropped (they contribute nothing to either product);
* ``XᵀA²X + Xᵀ(I−A)AX = BᵀB`` with ``B = A^½X``, and
  ``RegPinv(BᵀB)·XᵀA² = Bᵀ·RegPinv(BBᵀ)·A^{3/2}``: ``P2`` comes from the m×m Gram matrix
  instead of an n×n one;
* ``P1 = P2`` while ``Q = I`` (``η(I−Q)ᵀ(I−Q) = 0``);
* ``RegPinv(S)·R`` is a Cholesky solve when every eigenvalue of ``S`` is ≥ ``thr`` (there the
  regulariser ``Dec(0, thr, 0, λ, σ)`` is exactly 0), an eigendecomposition otherwise
  (Householder tridiagonalisation and implicit QL, :func:`symmetric_eigen`).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def cholesky(S, shift, L):  # pragma: no cover - compiled
    """Lower Cholesky factor of ``S − shift·I`` into ``L``; False when a pivot is not > 0
    (``S − shift·I`` not positive definite)."""
    m = S.shape[0]
    for j in range(m):
        d = S[j, j] - shift
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:  # also False for NaN
            return False
        d = np.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, m):
            s = S[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    return True


@njit(cache=True)
def cholesky_solve(L, R):  # pragma: no cover - compiled
    """``(L Lᵀ)⁻¹ R`` by forward and back substitution."""
    m, c = R.shape
    Y = R.copy()
    for j in range(c):
        for i in range(m):
            s = Y[i, j]
            for k in range(i):
                s -= L[i, k] * Y[k, j]
            Y[i, j] = s / L[i, i]
        for i in range(m - 1, -1, -1):
            s = Y[i, j]
            for k in range(i + 1, m):
                s -= L[k, i] * Y[k, j]
            Y[i, j] = s / L[i, i]
    return Y


@njit(cache=True)
def regularised(ev, lam, thr):  # pragma: no cover - compiled
    """``λ/(λ² + p(|λ|))`` per eigenvalue, ``p = Dec(0, thr, 0, lam, ·)`` (0 where both vanish)."""
    f = np.empty(ev.size)
    for i in range(ev.size):
        s = abs(ev[i])
        t = min(max(s / thr, 0.0), 1.0)
        p = lam * (0.5 * np.cos(np.pi * t) + 0.5)
        f[i] = ev[i] / (ev[i] * ev[i] + p) if (ev[i] != 0.0 or p > 0.0) else 0.0
    return f


#: QL sweeps allowed per eigenvalue in :func:`tridiagonal_ql` (EISPACK's limit is 30; it
#: converges in 1–3 on iCAT's matrices): past it the caller falls back to LAPACK.
MAX_QL_SWEEPS = 30


@njit(cache=True)
def householder_tridiagonal(V, d, e):  # pragma: no cover - compiled
    """EISPACK ``tred2`` (as in JAMA, public domain): ``V`` (the symmetric matrix on entry)
    becomes the orthogonal ``Z`` with ``ZᵀAZ`` tridiagonal, diagonal ``d``, sub-diagonal
    ``e[1:]``."""
    n = V.shape[0]
    for j in range(n):
        d[j] = V[n - 1, j]
    for i in range(n - 1, 0, -1):
        scale = 0.0
        h = 0.0
        for k in range(i):
            scale += abs(d[k])
        if scale == 0.0:
            e[i] = d[i - 1]
            for j in range(i):
                d[j] = V[i - 1, j]
                V[i, j] = 0.0
                V[j, i] = 0.0
        else:
            for k in range(i):
                d[k] /= scale
                h += d[k] * d[k]
            f = d[i - 1]
            g = -np.sqrt(h) if f > 0 else np.sqrt(h)
            e[i] = scale * g
            h = h - f * g
            d[i - 1] = f - g
            e[:i] = 0.0
            for j in range(i):
                f = d[j]
                V[j, i] = f
                g = e[j] + V[j, j] * f
                for k in range(j + 1, i):
                    g += V[k, j] * d[k]
                    e[k] += V[k, j] * f
                e[j] = g
            f = 0.0
            for j in range(i):
                e[j] /= h
                f += e[j] * d[j]
            hh = f / (h + h)
            for j in range(i):
                e[j] -= hh * d[j]
            for j in range(i):
                f = d[j]
                g = e[j]
                for k in range(j, i):
                    V[k, j] -= f * e[k] + g * d[k]
                d[j] = V[i - 1, j]
                V[i, j] = 0.0
        d[i] = h
    accumulate_householder(V, d, e)


@njit(cache=True)
def accumulate_householder(V, d, e):  # pragma: no cover - compiled
    """The end of ``tred2``: the Householder vectors left in ``V`` multiplied out into ``Z``;
    ``d`` gets the diagonal."""
    n = V.shape[0]
    for i in range(n - 1):
        V[n - 1, i] = V[i, i]
        V[i, i] = 1.0
        h = d[i + 1]
        if h != 0.0:
            for k in range(i + 1):
                d[k] = V[k, i + 1] / h
            for j in range(i + 1):
                g = 0.0
                for k in range(i + 1):
                    g += V[k, i + 1] * V[k, j]
                for k in range(i + 1):
                    V[k, j] -= g * d[k]
        for k in range(i + 1):
            V[k, i + 1] = 0.0
    for j in range(n):
        d[j] = V[n - 1, j]
        V[n - 1, j] = 0.0
    V[n - 1, n - 1] = 1.0
    e[0] = 0.0


@njit(cache=True)
def tridiagonal_ql(d, e, V):  # pragma: no cover - compiled
    """EISPACK ``tql2`` (as in JAMA): implicit QL on the tridiagonal ``(d, e)``, rotations
    accumulated into ``V``; ``d`` ends as the eigenvalues (unsorted), ``V``'s columns the
    eigenvectors. False when an eigenvalue needs more than :data:`MAX_QL_SWEEPS` sweeps."""
    n = d.size
    for i in range(1, n):
        e[i - 1] = e[i]
    e[n - 1] = 0.0
    f = 0.0
    tst1 = 0.0
    eps = 2.0**-52
    for l in range(n):  # noqa: E741 - EISPACK's name
        tst1 = max(tst1, abs(d[l]) + abs(e[l]))
        m = l
        while m < n - 1 and not abs(e[m]) <= eps * tst1:
            m += 1
        sweeps = 0
        while m > l:
            sweeps += 1
            if sweeps > MAX_QL_SWEEPS:
                return False
            g = d[l]
            p = (d[l + 1] - g) / (2.0 * e[l])
            r = -np.hypot(p, 1.0) if p < 0 else np.hypot(p, 1.0)
            d[l] = e[l] / (p + r)
            d[l + 1] = e[l] * (p + r)
            dl1 = d[l + 1]
            h = g - d[l]
            for i in range(l + 2, n):
                d[i] -= h
            f += h
            p = d[m]
            c = c2 = c3 = 1.0
            el1 = e[l + 1]
            s = s2 = 0.0
            for i in range(m - 1, l - 1, -1):
                c3 = c2
                c2 = c
                s2 = s
                g = c * e[i]
                h = c * p
                r = np.hypot(p, e[i])
                e[i + 1] = s * r
                s = e[i] / r
                c = p / r
                p = c * d[i] - s * g
                d[i + 1] = h + s * (c * g + s * d[i])
                for k in range(n):
                    h = V[k, i + 1]
                    V[k, i + 1] = s * V[k, i] + c * h
                    V[k, i] = c * V[k, i] - s * h
            p = -s * s2 * c3 * el1 * e[l] / dl1
            e[l] = s * p
            d[l] = c * p
            if not abs(e[l]) > eps * tst1:
                break
        d[l] = d[l] + f
        e[l] = 0.0
    return True


@njit(cache=True)
def symmetric_eigen(S):  # pragma: no cover - compiled
    """Eigenvalues and orthonormal eigenvectors of the symmetric ``S`` (its lower triangle):
    Householder tridiagonalisation and implicit QL, ~30 % faster than numba's LAPACK
    ``dsyevd`` call on 13×13 (docs/performance.md); ``np.linalg.eigh`` when QL does not
    converge or ``S`` is not finite."""
    n = S.shape[0]
    V = S.copy()
    d = np.empty(n)
    e = np.zeros(n)
    if np.isfinite(S).all():
        householder_tridiagonal(V, d, e)
        if tridiagonal_ql(d, e, V):
            return d, V
    ev, V = np.linalg.eigh(S)
    return ev, np.ascontiguousarray(V)  # LAPACK's is Fortran-ordered: one layout for numba


@njit(cache=True)
def reg_pinv_apply(S, R, lam, thr):  # pragma: no cover - compiled
    """``RegPinv(S, lam, thr) · R`` for a symmetric PSD ``S``.

    When ``S − thr·I`` has a Cholesky factor, every eigenvalue is ≥ thr, where the regulariser
    is 0 and ``RegPinv(S) = S⁻¹``: a Cholesky solve. Otherwise ``V diag(λ/(λ² + p)) Vᵀ R`` from
    :func:`symmetric_eigen` of the symmetric part."""
    m = S.shape[0]
    if m == 1:
        return R * regularised(S[0], lam, thr)[0]
    L = np.empty((m, m))
    if cholesky(S, thr, L) and cholesky(S, 0.0, L):
        return cholesky_solve(L, R)
    ev, V = symmetric_eigen(0.5 * (S + S.T))
    return (V * regularised(ev, lam, thr)) @ (V.T @ R)


@njit(cache=True)
def task(a, J, Q, rho, xdot, lam, thr, priority_weight, q_is_identity):  # pragma: no cover
    """One iCAT task (docs/icat.md) on rows whose activations are all > 0: the new ``(Q, ρ)``.

    ``P2 = RegPinv(XᵀAX)·XᵀA²`` from the m×m Gram ``BBᵀ`` when m < n (``B = A^½ X``), the n×n
    matrix otherwise; ``P1 = RegPinv(XᵀAX + η(I−Q)ᵀ(I−Q))·XᵀA²`` (``= P2`` while ``Q = I``)."""
    m, n = J.shape
    X = J @ Q
    sqrt_a = np.sqrt(a)
    B = X * sqrt_a.reshape(m, 1)
    XtAA = X.T * (a * a)
    if m < n:
        P2 = B.T @ reg_pinv_apply(B @ B.T, np.diag(a * sqrt_a), lam, thr)
    else:
        P2 = reg_pinv_apply(B.T @ B, XtAA, lam, thr)
    if q_is_identity:
        P1 = P2
        QP2 = P2
    else:
        I_Q = np.eye(n) - Q
        P1 = reg_pinv_apply(B.T @ B + priority_weight * (I_Q.T @ I_Q), XtAA, lam, thr)
        QP2 = Q @ P2
    QP2W = QP2 @ (X @ P1)
    rho_new = rho + QP2W @ (xdot - J @ rho)
    Q_new = Q - QP2 @ X
    return Q_new, rho_new


@njit(cache=True)
def skipped_rows_finite(J, Q, rho, xdot):  # pragma: no cover - compiled
    """True when a zero-activation block contributes exactly nothing: ``JQ``, ``Jρ`` and ``ẋ``
    finite (the reference multiplies them by zeros; an Inf or NaN there would not vanish)."""
    return np.isfinite(J @ Q).all() and np.isfinite(J @ rho).all() and np.isfinite(xdot).all()


@njit(cache=True)
def solve(J, rows, ptr, params, damping):  # pragma: no cover - compiled
    """Every level (rows ``ptr[k]:ptr[k+1]``, parameters ``params[k]``), then the damping task.

    ``rows`` holds the activations, references, lower and upper bounds of the ``m`` rows of
    ``J``, one after the other. Returns ``(Q, ρ, w)`` with the slacks ``w = J ρ −
    proj_[lower, upper](J ρ)`` of every row; ``ρ`` is NaN when the input is outside what this
    path reproduces (negative activations, non-finite rows): the caller then asks the reference.
    """
    m, n = J.shape
    a, xdot = rows[:m], rows[m : 2 * m]
    Q = np.eye(n)
    rho = np.zeros(n)
    w = np.zeros(m)
    q_is_identity = True
    if not (a >= 0.0).all():
        rho[:] = np.nan
        return Q, rho, w, False
    for k in range(ptr.size - 1):
        s, e = ptr[k], ptr[k + 1]
        active = np.flatnonzero(a[s:e] != 0.0) + s
        if active.size < e - s and not skipped_rows_finite(J[s:e], Q, rho, xdot[s:e]):
            rho[:] = np.nan
            return Q, rho, w, False
        if active.size == 0:  # the level asks nothing: (Q, ρ) unchanged
            continue
        Q, rho = task(
            a[active],
            np.ascontiguousarray(J[active]),  # fancy indexing gives layout "A"
            Q,
            rho,
            xdot[active],
            params[k, 0],
            params[k, 1],
            params[k, 2],
            q_is_identity,
        )
        q_is_identity = False
    Q, rho = task(
        np.ones(n),
        np.eye(n),
        Q,
        rho,
        np.zeros(n),
        damping[0],
        damping[1],
        damping[2],
        q_is_identity,
    )
    y = J @ rho
    lower, upper = rows[2 * m : 3 * m], rows[3 * m :]
    for i in range(m):  # tasks.interval_residual
        w[i] = max(y[i] - upper[i], 0.0) + min(y[i] - lower[i], 0.0)
    return Q, rho, w, np.isfinite(rho).all()
