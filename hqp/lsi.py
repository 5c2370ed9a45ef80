"""The level problem of the cascade and its linear algebra: least squares under two-sided
linear constraints,

    min ½‖E v − f‖²   s.t.   lo ≤ M v ≤ up                                   (LSI)

(docs/numerics.md), and its minimiser on a working set ``{M_W v = beta}`` — the step of hqp's
active-set method (:mod:`hqp.active_set`) and of its polish.

Least-squares subproblems use Householder QR with rows sorted by decreasing norm and column
pivoting, which is row-wise backward stable: a row of norm 1e-6 next to one of norm 1e6 keeps
its own relative accuracy (plain SVD would blur it by ``eps·‖E‖``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .exact import exact_residuals


@dataclass
class LsiProblem:
    """``min ½‖E v − f‖²  s.t.  lo ≤ M v ≤ up`` (``M`` with unit rows, ``±inf`` for no side).

    ``offset`` is the size of the point the problem is posed around (the cascade's ``‖ẏ‖``):
    its bounds are differences ``bound − a·ẏ`` and carry that much round-off.
    """

    E: np.ndarray
    f: np.ndarray
    M: np.ndarray
    lo: np.ndarray
    up: np.ndarray
    offset: float = 0.0

    def objective(self, v: np.ndarray) -> float:
        r = self.E @ v - self.f
        return 0.5 * float(r @ r)

    def gradient(self, v: np.ndarray) -> np.ndarray:
        return self.E.T @ (self.E @ v - self.f)

    def gradient_scale(self, v: np.ndarray) -> float:
        """Size of the terms that make up the gradient, ``‖EᵀE v‖ + ‖Eᵀf‖``."""
        return float(np.linalg.norm(self.E.T @ (self.E @ v)) + np.linalg.norm(self.E.T @ self.f))

    def gradient_roundoff(self, v: np.ndarray) -> float:
        """Round-off in the gradient (times eps): ``‖E‖²(‖v‖ + offset)`` — ``f`` is a residual
        computed at a point of size ``offset``. It is what is left when the objective is 0
        and the gradient is nothing but round-off."""
        e = float(np.linalg.norm(self.E))
        return e * e * (float(np.linalg.norm(v)) + self.offset) + 1e-300

    def row_scale(self, v: np.ndarray) -> float:
        """The magnitude a unit row's violation is judged against: ``‖v‖ + offset``, the scale
        of the round-off in ``M v`` and in the bounds. Bounds themselves do not enter: a "free"
        bound of 1e12 must not loosen the test of the rows near it."""
        return float(np.linalg.norm(v)) + self.offset + 1e-300

    def violation(self, v: np.ndarray) -> np.ndarray:
        y = self.M @ v
        return np.maximum(self.lo - y, 0.0) + np.maximum(y - self.up, 0.0)

    def own_scale(self, v: np.ndarray) -> np.ndarray:
        """Per row, the round-off scale of that row alone: ``offset + |M_i|·|v|`` (never above
        :meth:`row_scale`, the rows being unit). A row that does not contain a long component
        of ``v`` (the slack of a row of norm 4e-6, 4.7e5 long) is not judged against it: judged
        against ``‖v‖``, a higher level's lock was left violated by 15× the tolerance of ẏ
        (fuzz ``scaled`` 2026006932, level 0 off by 1.4e-4)."""
        return self.offset + np.abs(self.M) @ np.abs(v) + 1e-300

    def feasible(self, v: np.ndarray, tol: float) -> bool:
        return bool(np.all(self.violation(v) <= tol * self.own_scale(v)))


def graded_lstsq(A: np.ndarray, b: np.ndarray, rcond: float, scale: float | None = None):
    """A minimiser of ``‖A u − b‖`` that is row-wise stable for rows of very different norms.

    Rows are sorted by decreasing norm and factored by Householder QR with column pivoting; the
    pivoted diagonal of ``R`` is cut at ``rcond · scale`` (default ``|R₀₀|``; pass the norm of
    the matrix ``A`` was projected from, or round-off of a flat direction counts as a pivot).
    The answer is a basic solution: zero along directions that no row sees.
    """
    m, n = A.shape
    if m == 0 or n == 0:
        return np.zeros(n)
    order = np.argsort(-row_norms(A), kind="stable")
    Q, R, perm = scipy.linalg.qr(A[order], mode="economic", pivoting=True)
    d = np.abs(np.diag(R))
    ref = (d[0] if d.size else 0.0) if scale is None else scale
    k = int((d > rcond * ref).sum()) if ref > 0 else 0
    u = np.zeros(n)
    if k:
        u[perm[:k]] = scipy.linalg.solve_triangular(R[:k, :k], Q[:, :k].T @ b[order])
    return u


def row_norms(A: np.ndarray) -> np.ndarray:
    """Row norms without overflow or underflow (rows scaled by their largest entry first)."""
    if A.size == 0:
        return np.zeros(A.shape[0])
    peak = np.abs(A).max(axis=1)
    safe = np.where(peak > 0, peak, 1.0)
    return peak * np.linalg.norm(A / safe[:, None], axis=1)


def null_basis(M: np.ndarray, n: int, rank_tol: float) -> np.ndarray:
    """Orthonormal basis of ``{p : M p = 0}`` (rows of ``M`` of comparable norm)."""
    if M.shape[0] == 0:
        return np.eye(n)
    _, s, Vt = np.linalg.svd(M, full_matrices=True)
    rank = int((s > rank_tol * s[0]).sum()) if s.size and s[0] > 0 else 0
    return Vt[rank:].T


def minimiser_on(p: LsiProblem, W: np.ndarray, beta: np.ndarray, v: np.ndarray, num):
    """A minimiser of the objective on ``{M_W u = beta}``, zero along every direction that
    neither the objective nor the working rows see.

    The start ``v`` only sizes the problem: keeping its components along such flat
    directions would keep whatever a backend left there (ProxQP, unregularised, wanders to
    1e8), and every later tolerance scales with ``‖ẏ‖``.
    """
    n = v.size
    if W.size:
        MW = p.M[W]
        v = np.linalg.lstsq(MW, beta, rcond=None)[0]  # minimum-norm point of the working set
        Y = null_basis(MW, n, num.rank_tol)
    else:
        v, Y = np.zeros(n), np.eye(n)
    if Y.shape[1] == 0:
        return v
    u = graded_lstsq(p.E @ Y, p.f - p.E @ v, num.lstsq_rcond, float(np.linalg.norm(p.E)))
    target = v + Y @ u
    if W.size:
        # ``M_W Y`` is round-off, ``eps`` per entry of the dense basis ``Y``: a step 1e8 long
        # along one light slack leaked 1e-8 into every working row, and the held rows (the
        # higher levels' locks) drifted off their bounds by that much. One step of iterative
        # refinement puts the rows that leaked beyond the round-off of their own terms back;
        # the others are left alone (a correction of round-off moves the optimum of a level
        # weighted 1e6 by more than its criterion: fuzz ``scaled`` 77001006).
        leak = beta - MW @ target
        own = num.lstsq_rcond * (np.abs(MW) @ np.abs(target) + np.abs(beta))
        leak[np.abs(leak) <= own] = 0.0
        if leak.any():
            target = target + np.linalg.lstsq(MW, leak, rcond=None)[0]
    return target


def refined_minimiser(p: LsiProblem, W: np.ndarray, beta: np.ndarray, target: np.ndarray, num):
    """``target`` (:func:`minimiser_on`'s minimiser on ``{M_W u = beta}``) after one step of
    iterative refinement: the same problem solved for the correction, its residuals (working
    rows and objective) exactly rounded.

    A working row far from the origin puts round-off of its *bound* into every variable it
    touches: the slack of a row of norm 1.5e-5 left 1.16 short is 7.8e4 (unit row), and the
    minimum-norm point of ``M_W u = beta`` then carries 1e-11 in the step ``z``, which the
    objective fixes only to 5e-12 along a direction one light row sees. The active set stopped
    there (no gain beyond round-off: the objective differs by 1e-16 relative), level 0 kept a
    row of norm 1.6e3 at its bound where the optimum leaves it 1.6e-8 outside, and every lower
    level came out 2.1e-8 relative high (fuzz ``scaled`` 1242003769, every backend). The
    correction's own data are the residuals, so its round-off is theirs."""
    n = target.size
    if W.size:
        MW = p.M[W]
        step = np.linalg.lstsq(MW, -exact_residuals(MW, target, beta), rcond=None)[0]
        Y = null_basis(MW, n, num.rank_tol)
    else:
        step, Y = np.zeros(n), np.eye(n)
    if Y.shape[1]:
        r = -exact_residuals(p.E, target + step, p.f)
        step = step + Y @ graded_lstsq(p.E @ Y, r, num.lstsq_rcond, float(np.linalg.norm(p.E)))
    return target + step
