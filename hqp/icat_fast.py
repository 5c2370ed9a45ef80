"""Fast iCAT: the formulas of :mod:`hqp.icat` (docs/icat.md), compiled, on eigendecompositions.

Every matrix iCAT regularises is symmetric positive semi-definite,
``M = XᵀA²X + Xᵀ(I−A)AX + η(I−Q)ᵀ(I−Q)``, so its SVD is an eigendecomposition
``M = V diag(λ) Vᵀ`` with ``σ = |λ|`` (``λ`` is ≥ 0 up to round-off). The regularised
pseudo-inverse ``V diag(σ/(σ² + Dec(0, thr, 0, λ_reg, σ))) Uᵀ`` then reads
``V diag(λ/(λ² + p(|λ|))) Vᵀ`` — the sign of a round-off-negative eigenvalue carried by ``U``
in the SVD is carried by ``λ`` here. ``numpy.linalg.eigh`` (LAPACK ``dsyevd``) on the symmetric
part replaces the SVD; the whole step (every level and the damping task) runs in one compiled
call. :class:`FastICAT` agrees with :class:`hqp.ICAT` to round-off (tests/test_icat_fast.py)
and falls back to it on anything unexpected.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from . import hierarchy
from .errors import ConfigurationError
from .hierarchy import Level
from .icat import DAMPING_PARAMS, ICAT
from .solution import Solution


def _compiled():
    from numba import njit  # imported on first use: ``import hqp`` stays light

    @njit(cache=True)
    def reg_pinv_sym(M, lam, thr):  # pragma: no cover - compiled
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
    def task(a, J, Q, rho, xdot, lam, thr, eta):  # pragma: no cover - compiled
        n = Q.shape[0]
        X = J @ Q
        XtAA = X.T * (a * a)
        base = XtAA @ X + (X.T * ((1.0 - a) * a)) @ X
        I_Q = np.eye(n) - Q
        P1 = reg_pinv_sym(base + eta * (I_Q.T @ I_Q), lam, thr) @ XtAA
        P2 = reg_pinv_sym(base, lam, thr) @ XtAA
        QP2W = Q @ P2 @ (X @ P1)
        rho_new = rho - QP2W @ (J @ rho) + QP2W @ xdot
        Q_new = Q @ (np.eye(n) - P2 @ X)
        return Q_new, rho_new

    @njit(cache=True)
    def solve(J, a, xdot, ptr, params, damping):  # pragma: no cover - compiled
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
        Q, rho = task(
            np.ones(n), np.eye(n), Q, rho, np.zeros(n), damping[0], damping[1], damping[2]
        )
        return Q, rho

    return solve


_SOLVE = None


class FastICAT(ICAT):
    """:class:`hqp.ICAT` with the compiled step; same interface, same answers to round-off."""

    def __init__(self, damping: tuple[float, float, float] = DAMPING_PARAMS):
        super().__init__(damping)
        global _SOLVE
        if _SOLVE is None:
            _SOLVE = _compiled()
        self._solve = _SOLVE
        self._damping = np.array(self.damping, dtype=float)
        self.fallbacks = 0

    def __repr__(self) -> str:
        return "FastICAT()"

    def solve(self, levels: Sequence[Level]) -> Solution:
        start = time.perf_counter()
        hierarchy.validate(levels)
        tasks = [t for level in levels for t in level]
        ptr = [0]
        for level in levels:
            ptr.append(ptr[-1] + sum(t.J.shape[0] for t in level))
        params = np.array([_params(k, lv) for k, lv in enumerate(levels, start=1)])
        J = np.concatenate([t.J for t in tasks])
        try:
            Q, rho = self._solve(
                J,
                np.concatenate([t.activation for t in tasks]),
                np.concatenate([t.reference for t in tasks]),
                np.array(ptr, dtype=np.int64),
                params,
                self._damping,
            )
            if not np.all(np.isfinite(rho)):
                raise FloatingPointError("non-finite iCAT step")
        except Exception:  # the reference answers (or raises the documented error) instead
            self.fallbacks += 1
            return super().solve(levels)
        y = J @ rho
        w = []
        for level, a, b in zip(levels, ptr[:-1], ptr[1:], strict=True):
            lo = np.concatenate([t.lower for t in level])
            up = np.concatenate([t.upper for t in level])
            w.append(np.maximum(y[a:b] - up, 0.0) + np.minimum(y[a:b] - lo, 0.0))
        return Solution(
            x=rho,
            slacks=w,
            status=["icat"] * len(levels),
            backend="icat",
            solve_time=time.perf_counter() - start,
            extras={"Q": Q, "kernel": "numba"},
        )


def _params(k: int, level: Level) -> tuple[float, float, float]:
    """The level's common ``(λ, threshold, η)``, as :class:`hqp.ICAT` requires."""
    first = level[0].icat
    if any(t.icat != first for t in level):
        names = ", ".join(f"{t.name}={t.icat}" for t in level)
        raise ConfigurationError(f"level {k}: tasks have different iCAT parameters ({names})")
    return first
