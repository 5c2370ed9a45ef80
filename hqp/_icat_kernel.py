"""Compiled iCAT step for :mod:`hqp.icat_fast` (module-level so that numba's on-disk cache
applies; imported on first use so that ``import hqp`` stays light)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def reg_pinv_sym(M, lam, thr):  # pragma: no cover - compiled
    """``RegPinv`` of a symmetric PSD ``M`` via ``eigh``: ``V diag(λ/(λ² + p(|λ|))) Vᵀ``."""
    S = 0.5 * (M + M.T)
    ev, V = np.linalg.eigh(S)
    f = np.empty(ev.size)
    for i in range(ev.size):
        s = abs(ev[i])
        t = min(max(s / thr, 0.0), 1.0)
        p = lam * (0.5 * np.cos(np.pi * t) + 0.5)
        f[i] = ev[i] / (ev[i] * ev[i] + p) if (ev[i] != 0.0 or p > 0.0) else 0.0
    return (V * f) @ V.T


@njit(cache=True)
def task(a, J, Q, rho, xdot, lam, thr, priority_weight):  # pragma: no cover - compiled
    """One iCAT task (docs/icat.md), as :func:`hqp.icat.icat_task`: the new ``(Q, ρ)``."""
    n = Q.shape[0]
    X = J @ Q
    XtAA = X.T * (a * a)
    base = XtAA @ X + (X.T * ((1.0 - a) * a)) @ X
    I_Q = np.eye(n) - Q
    P1 = reg_pinv_sym(base + priority_weight * (I_Q.T @ I_Q), lam, thr) @ XtAA
    P2 = reg_pinv_sym(base, lam, thr) @ XtAA
    QP2W = Q @ P2 @ (X @ P1)
    rho_new = rho - QP2W @ (J @ rho) + QP2W @ xdot
    Q_new = Q @ (np.eye(n) - P2 @ X)
    return Q_new, rho_new


@njit(cache=True)
def solve(J, a, xdot, ptr, params, damping):  # pragma: no cover - compiled
    """Every level (rows ``ptr[k]:ptr[k+1]``, parameters ``params[k]``), then the damping task."""
    n = J.shape[1]
    Q = np.eye(n)
    rho = np.zeros(n)
    for k in range(ptr.size - 1):
        s, e = ptr[k], ptr[k + 1]
        Q, rho = task(
            a[s:e],
            np.ascontiguousarray(J[s:e]),
            Q,
            rho,
            xdot[s:e],
            params[k, 0],
            params[k, 1],
            params[k, 2],
        )
    Q, rho = task(np.ones(n), np.eye(n), Q, rho, np.zeros(n), damping[0], damping[1], damping[2])
    return Q, rho
