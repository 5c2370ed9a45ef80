"""Compiled manipulability and its gradient for :class:`robots.kinematics.Kinematics`
(docs/performance.md); module-level so that numba's on-disk cache can keep it.

One call does what the readable path of :mod:`robots.kinematics` does with half a dozen LAPACK
and numpy calls (~30 µs at these sizes, almost all call overhead): the Gram matrix
``G = Je Jeᵀ`` (m × m), its Cholesky factor ``G = L Lᵀ``, ``μ = √det G = Π L_ii``, the test that
no singular value needs damping, ``X = G⁻¹ Je = (Je⁺)ᵀ`` by two triangular solves, and the
closed-form gradient ``Jμ_k = μ·tr(∂Je/∂q_k · Xᵀ)`` of
:func:`robots.kinematics.manipulability_gradient` (same sums, written as loops). It declines
(returns False) wherever the readable path would leave the normal equations, so the caller then
takes that path; tests/test_fast_kinematics.py checks both agree to round-off on random states.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def manipulability_and_gradient(Je, min_sv, grad):  # pragma: no cover (compiled)
    """``μ`` and ``grad[k] = Jμ_k`` (n,) of a 6 × n ``Je = [ω-rows; v-rows]``, and whether the
    normal equations were valid: ``(μ, ok)``; ``ok = False`` leaves ``grad`` unspecified.

    ``ok`` needs ``m ≤ n``, ``m > 1``, ``G`` numerically positive definite (every Cholesky pivot
    > 0) and ``μ > min_sv·(tr G/(m − 1))^((m − 1)/2)``, the lower bound on ``σ_min`` of
    :meth:`robots.kinematics.Kinematics._manipulability_pinv_t`.
    """
    m, n = Je.shape
    if m > n or m < 2:
        return 0.0, False
    G = np.empty((m, m))  # (loops: a BLAS call costs more than these 6 × 6 × n products)
    for i in range(m):
        for j in range(i + 1):
            s = 0.0
            for c in range(n):
                s += Je[i, c] * Je[j, c]
            G[i, j] = s
            G[j, i] = s
    L = np.zeros((m, m))
    mu = 1.0
    for j in range(m):
        d = G[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:  # not positive definite (or NaN)
            return 0.0, False
        ljj = math.sqrt(d)
        L[j, j] = ljj
        mu *= ljj
        for i in range(j + 1, m):
            s = G[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / ljj
    trace = 0.0
    for i in range(m):
        trace += G[i, i]
    if not mu > min_sv * (trace / (m - 1)) ** ((m - 1) / 2):
        return mu, False
    # X = G⁻¹ Je: L Y = Je, then Lᵀ X = Y (column by column)
    X = np.empty((m, n))
    for c in range(n):
        for i in range(m):
            s = Je[i, c]
            for k in range(i):
                s -= L[i, k] * X[k, c]
            X[i, c] = s / L[i, i]
        for i in range(m - 1, -1, -1):
            s = X[i, c]
            for k in range(i + 1, m):
                s -= L[k, i] * X[k, c]
            X[i, c] = s / L[i, i]
    _gradient(Je, X, mu, grad)
    return mu, True


@njit(cache=True)
def _cross(a0, a1, a2, b0, b1, b2):  # pragma: no cover (compiled)
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def _gradient(Je, X, mu, grad):  # pragma: no cover (compiled)
    """:func:`robots.kinematics.manipulability_gradient` into ``grad``: with ``c_j = z_j × xω_j +
    v_j × xv_j`` and ``d_j = xv_j × z_j``, ``grad_k = μ (z_k·Σ_{j≥k} c_j + v_k·Σ_{j<k} d_j)``."""
    n = Je.shape[1]
    a0 = a1 = a2 = 0.0  # Σ_{j ≥ k} c_j, from the last joint down
    for k in range(n - 1, -1, -1):
        z0, z1, z2 = Je[0, k], Je[1, k], Je[2, k]
        p0, p1, p2 = _cross(z0, z1, z2, X[0, k], X[1, k], X[2, k])
        r0, r1, r2 = _cross(Je[3, k], Je[4, k], Je[5, k], X[3, k], X[4, k], X[5, k])
        a0 += p0 + r0
        a1 += p1 + r1
        a2 += p2 + r2
        grad[k] = z0 * a0 + z1 * a1 + z2 * a2
    b0 = b1 = b2 = 0.0  # Σ_{j < k} d_j
    for k in range(n):
        grad[k] = mu * (grad[k] + (Je[3, k] * b0 + Je[4, k] * b1 + Je[5, k] * b2))
        d0, d1, d2 = _cross(X[3, k], X[4, k], X[5, k], Je[0, k], Je[1, k], Je[2, k])
        b0 += d0
        b1 += d1
        b2 += d2


@njit(cache=True)
def flange_jacobian(J, bRv6, out):  # pragma: no cover (compiled)
    """``out = bRv6 · J[[3, 4, 5, 0, 1, 2], 6:]`` (6 × n_arm): :attr:`Kinematics.bJe` from
    Pinocchio's flange Jacobian (rows ``[v; ω]``, columns ``[free flyer (6); q̇]``), the product
    written out (numpy's is a BLAS call, which rounds with fused multiply-adds: the two agree to
    round-off, tests/test_fast_kinematics.py)."""
    n = J.shape[1] - 6
    for i in range(6):
        for c in range(n):
            s = 0.0
            for k in range(6):
                s += bRv6[i, k] * J[(k + 3) % 6, 6 + c]
            out[i, c] = s


@njit(cache=True)
def flange_manipulability(J, bRv6, min_sv, grad):  # pragma: no cover (compiled)
    """:func:`manipulability_and_gradient` of ``bJe`` = :func:`flange_jacobian` ``(J, bRv6)``:
    one call from Pinocchio's Jacobian to ``(μ, ok)`` and ``grad``."""
    Je = np.empty((6, J.shape[1] - 6))
    flange_jacobian(J, bRv6, Je)
    return manipulability_and_gradient(Je, min_sv, grad)
