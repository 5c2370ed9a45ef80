"""The cascaded QP (docs/cascade.md): one QP per priority level, higher levels locked at their
optimum.

Level ``k`` solves ``min ½‖w‖²`` over ``(ẏ, w)`` subject to ``l_k ≤ J_k ẏ − w ≤ u_k`` and every
higher level ``j`` locked at its optimal slack ``w_j*``; a last level minimises ``‖ẏ‖²``, which
makes ``ẏ`` unique.

How the locks are kept exact and rank-safe:

* **Nullspace parametrisation.** Locked *equality* rows (equality tasks, and inequality rows
  whose optimal slack is non-zero, which the optimum pins to ``J ẏ = bound + w*``) are never
  handed to a backend. The cascade keeps the current solution ``x`` and an orthonormal basis
  ``Z`` of the nullspace of every locked equality row; a level's QP is posed in ``z`` with
  ``ẏ = x + Z z``. ``Z`` is updated by an SVD of the new rows projected on it, with the rank
  decided by :data:`RANK_TOL`, so linearly dependent locked rows cannot make a backend fail.
* **Inequality locks.** Inequality rows met with zero slack stay inequalities
  ``l ≤ J ẏ ≤ u`` for every lower level (their bounds widened to the achieved value when a
  backend left a violation below :data:`ACTIVE_TOL`, so the next QP is always feasible).
* **Closed form first.** Each level first tries the least-squares step of its equality rows in
  the nullspace (min-norm, SVD). If that point satisfies the level's inequality rows and every
  locked inequality, it is optimal (zero inequality slack, least-squares equality slack) and no
  QP is needed; otherwise the level QP goes to the backend. The final minimum-norm level is
  handled the same way.

Numerics (all named module constants, overridable per solver):

* regularization ``ε`` (per backend, :data:`hqp.backends.CASCADE_NUMERICS`): ``½ε‖z‖²``
  added to each level QP so that its Hessian is positive definite (quadprog needs it); alone it
  would perturb ``‖w_k‖²`` by ``O(ε‖z‖²)``, which the proximal refinement below removes.
* :data:`RANK_TOL`: singular values below ``RANK_TOL·max(1, σ_max)`` count as zero.
* :data:`ACTIVE_TOL`: an inequality row whose slack exceeds it is locked as an equality.
* :data:`FEASIBILITY_TOL`: tolerance of the closed-form feasibility test.
* proximal refinements (per backend, same table): extra solves of a level QP with the ``ε``
  term centred on the previous answer (proximal point), which removes the regularisation bias.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from . import hierarchy
from .backends import (
    BACKEND_SETTINGS,
    CASCADE_NUMERICS,
    DEFAULT_CASCADE_NUMERICS,
    resolve_backend,
    solve_dense_qp,
)
from .errors import BackendError, ConfigurationError
from .hierarchy import Level, StackedLevel
from .solution import Solution
from .tasks import interval_residual

RANK_TOL = 1e-9
ACTIVE_TOL = 1e-9
FEASIBILITY_TOL = 1e-10


class CascadeQP:
    """Cascaded-QP hierarchical solver on a :mod:`qpsolvers` backend.

    Args:
        backend: any installed qpsolvers backend (``"proxsuite"`` is accepted for ``proxqp``).
        settings: backend settings overriding :data:`hqp.backends.BACKEND_SETTINGS`.
        regularization, proximal_refinements: override the backend's CASCADE_NUMERICS entry.
        rank_tol, active_tol, feasibility_tol: see the module docstring.
        damping: Tikhonov weight ``μ`` on the step of levels with equality rows, 0 (off) by
            default: such a level minimises ``‖w‖² + μ‖Δẏ‖²`` (closed form ``σ/(σ² + μ)`` per
            singular value), which bounds the gain from task rates to ``ẏ`` by ``1/(2√μ)`` near
            singularities — including those that an active inequality creates, which no
            singular value of the unconstrained rows reveals. With ``μ > 0`` each equality
            level is off its exact optimum by a relative ``μ/σ²``; ``0`` gives the exact
            lexicographic answer.
        kernel: ``"numpy"`` (this readable reference) or ``"numba"`` (the compiled fast path of
            docs/performance.md, with this reference as its fallback: same optima).
        warm_start: fast path only: start each level's active set from the previous solve of
            the same structure (certified, so the answer is the cold solve's).
    """

    transitions = "blend"  # hqp.protocol: the two actions' answers blended

    def __init__(
        self,
        backend: str = "quadprog",
        settings: dict | None = None,
        *,
        regularization: float | None = None,
        rank_tol: float = RANK_TOL,
        active_tol: float = ACTIVE_TOL,
        feasibility_tol: float = FEASIBILITY_TOL,
        proximal_refinements: int | None = None,
        damping: float = 0.0,
        kernel: str = "numpy",
        warm_start: bool = True,
    ):
        self.backend = resolve_backend(backend)
        self.settings = {**BACKEND_SETTINGS.get(self.backend, {}), **(settings or {})}
        default_eps, default_refinements = CASCADE_NUMERICS.get(
            self.backend, DEFAULT_CASCADE_NUMERICS
        )
        self.regularization = default_eps if regularization is None else regularization
        self.rank_tol = rank_tol
        self.active_tol = active_tol
        self.feasibility_tol = feasibility_tol
        if not (np.isfinite(damping) and damping >= 0):
            raise ConfigurationError(f"damping must be a finite number ≥ 0, got {damping}")
        self.damping = float(damping)
        self.proximal_refinements = (
            default_refinements if proximal_refinements is None else proximal_refinements
        )
        # kernel="numba": the compiled fast path, this reference as its fallback (hqp/warm.py)
        self._fast = None if kernel == "numpy" else _fast_path(self, kernel, warm_start)

    def __repr__(self) -> str:
        extra = f", damping={self.damping:g}" if self.damping else ""
        return f"CascadeQP(backend={self.backend!r}{extra})"

    def solve(self, levels: Sequence[Level]) -> Solution:
        """Solve ``levels`` (highest priority first) and return the :class:`Solution`."""
        if self._fast is not None:
            return self._fast.solve(levels)
        start = time.perf_counter()
        n = hierarchy.validate(levels)
        stacked = [hierarchy.stack(level) for level in levels]
        run = _Run(self, n)
        status = [run.solve_level(k, level) for k, level in enumerate(stacked, start=1)]
        run.minimise_norm(len(stacked) + 1)
        x = run.x
        if not np.all(np.isfinite(x)):
            raise BackendError(
                f"backend {self.backend!r} returned a non-finite ẏ", backend=self.backend
            )
        return Solution(
            x=x,
            slacks=[s.residual(x) for s in stacked],
            status=status,
            backend=self.backend,
            solve_time=time.perf_counter() - start,
            qp_calls=run.qp_calls,
        )


def _fast_path(solver: CascadeQP, kernel: str, warm_start: bool):
    from .warm import KERNELS, KernelCascade

    if kernel not in KERNELS:
        raise ConfigurationError(f"unknown cascade kernel {kernel!r}; use one of {KERNELS}")
    return KernelCascade(solver, warm_start)


class _Run:
    """State of one cascade: current solution, locked nullspace basis, locked inequalities."""

    def __init__(self, solver: CascadeQP, n: int):
        self.solver = solver
        self.x = np.zeros(n)
        self.Z = np.eye(n)
        self.G = np.zeros((0, n))
        self.g_lo = np.zeros(0)
        self.g_up = np.zeros(0)
        self.qp_calls = 0

    # -- a level -------------------------------------------------------------------------------
    def solve_level(self, k: int, level: StackedLevel) -> str:
        Z, x = self.Z, self.x
        if Z.shape[1] == 0:
            return "locked"
        eq = level.is_equality
        A, b = level.J[eq], level.lower[eq]
        C, c_lo, c_up = level.J[~eq], level.lower[~eq], level.upper[~eq]
        candidate, basis = x, None
        if A.shape[0]:
            # One SVD of A Z gives both the min-norm least-squares step and the nullspace update.
            U, s, Vt = np.linalg.svd(A @ Z, full_matrices=True)
            rank = self._rank(s)
            s, mu = s[:rank], self.solver.damping
            step = Vt[:rank].T @ ((U[:, :rank].T @ (b - A @ x)) * (s / (s * s + mu)))
            candidate, basis = x + Z @ step, Vt[rank:].T
        if self._feasible(candidate, C, c_lo, c_up):
            # Equality rows keep their least-squares slack; inequality rows have none (≤ tol).
            self.x = candidate
            if basis is not None:
                self.Z = Z @ basis
            self._lock_inequalities(C, c_lo, c_up)
            return "closed-form"
        self.x = self._level_qp(k, A, b, C, c_lo, c_up)
        self._lock(level)
        return "qp"

    def _rank(self, s: np.ndarray) -> int:
        """Numerical rank: singular values above ``RANK_TOL · max(1, σ_max)``."""
        return int((s > self.solver.rank_tol * max(1.0, s[0])).sum()) if s.size else 0

    def _feasible(self, x, C, c_lo, c_up) -> bool:
        """Does ``x`` meet the rows ``C`` and every locked inequality, within FEASIBILITY_TOL?"""
        if C.shape[0]:
            tol = self.solver.feasibility_tol
            y = C @ x
            if (y < c_lo - tol * (1 + np.abs(c_lo))).any() or (
                y > c_up + tol * (1 + np.abs(c_up))
            ).any():
                return False
        if self.G.shape[0] == 0:
            return True
        g = self.G @ x
        return not ((g < self._g_lo_tol).any() or (g > self._g_up_tol).any())

    def _level_qp(self, k, A, b, C, c_lo, c_up) -> np.ndarray:
        """QP in ``(z, w)``: ``min ½‖AZz − r‖² + ½‖w‖² + ½ε‖z − c‖²`` under the locks and bounds.

        The proximal centre ``c`` starts at 0 (the current solution) and moves to the previous
        answer for ``proximal_refinements`` more solves: each pass shrinks the ``ε`` bias by about
        ``ε/(σ² + ε)``, so a level that can be met exactly is met to round-off.
        """
        x = self.x
        Z = self._relevant_basis(A, C)
        r, mc = Z.shape[1], C.shape[0]
        eps = self.solver.regularization
        AZ = A @ Z
        P = np.zeros((r + mc, r + mc))
        P[:r, :r] = AZ.T @ AZ + eps * np.eye(r)
        if A.shape[0]:  # damping acts on the equality rows' step, as in the closed form
            P[:r, :r] += self.solver.damping * np.eye(r)
        P[r:, r:] = np.eye(mc)
        q = np.zeros(r + mc)
        q[:r] = -AZ.T @ (b - A @ x)
        M, lo, up = self._locked_rows(r + mc, Z)
        M, lo, up = _stack_rows(
            (M, lo, up), (np.hstack([C @ Z, -np.eye(mc)]), c_lo - C @ x, c_up - C @ x)
        )
        z = np.zeros(r + mc)
        for _ in range(1 + self.solver.proximal_refinements):
            q_prox = q.copy()
            q_prox[:r] -= eps * z[:r]
            z = solve_dense_qp(P, q_prox, M, lo, up, self.solver.backend, self.solver.settings, k)
            self.qp_calls += 1
        return x + Z @ z[:r]

    def _relevant_basis(self, A, C) -> np.ndarray:
        """Orthonormal basis of the free directions that this level's QP can see.

        Directions of ``Z`` that neither the level's rows nor any locked inequality touch are
        flat: a backend may return anything along them (ProxQP, with no regularisation, went to
        1e17 there, and the round-off leaked into locked rows). Solving in the span of the rows
        instead loses nothing: the step is then zero along the flat directions, which is the
        minimum-change answer and leaves them to lower levels.
        """
        rows = np.vstack([A, C, self.G]) @ self.Z
        if rows.shape[0] == 0:
            return self.Z[:, :0]
        _, s, Vt = np.linalg.svd(rows, full_matrices=False)
        return self.Z @ Vt[: self._rank(s)].T

    def _locked_rows(self, width: int, Z: np.ndarray | None = None):
        """Locked inequalities in the current coordinates ``z`` (padded to ``width`` columns).

        Rows whose projection vanishes are constant and dropped; bounds are relaxed to include
        ``z = 0`` (at most the sub-tolerance violation a backend left), so the QP is feasible.
        """
        GZ = self.G @ (self.Z if Z is None else Z)
        keep = np.linalg.norm(GZ, axis=1) > self.solver.rank_tol
        g = self.G[keep] @ self.x
        M = np.zeros((int(keep.sum()), width))
        M[:, : GZ.shape[1]] = GZ[keep]
        # A further FEASIBILITY_TOL margin keeps z = 0 strictly inside: rows that the projection
        # makes parallel (r·z ≤ 0 and r·z ≥ 0, both tight) are otherwise a degenerate pair that
        # active-set backends (quadprog) can declare inconsistent.
        tol = self.solver.feasibility_tol
        lo = np.minimum(self.g_lo[keep] - g, 0.0) - tol * (1 + np.abs(self.g_lo[keep]))
        up = np.maximum(self.g_up[keep] - g, 0.0) + tol * (1 + np.abs(self.g_up[keep]))
        return _merge_parallel_rows(M, lo, up, GZ.shape[1])

    def _lock(self, level: StackedLevel) -> None:
        """Lock this level at the current ``x``: equalities into ``Z``, inequalities into ``G``."""
        J = level.J
        y = J @ self.x
        w = interval_residual(y, level.lower, level.upper)
        pinned = level.is_equality | (np.abs(w) > self.solver.active_tol)
        if pinned.any():
            self._restrict_nullspace(J[pinned])
        free = ~pinned
        self._lock_inequalities(J[free], level.lower[free], level.upper[free])

    def _lock_inequalities(self, C, lo, up) -> None:
        """Keep rows met with zero slack as inequalities, bounds widened to the achieved value."""
        fixed = lo == up  # an inequality with equal bounds is an equality: pin it in the nullspace
        if fixed.any():
            self._restrict_nullspace(C[fixed])
        keep = ~fixed & (np.isfinite(lo) | np.isfinite(up))
        if not keep.any():
            return
        C, lo, up = C[keep], lo[keep], up[keep]
        y = C @ self.x
        self.G = np.vstack([self.G, C])
        self.g_lo = np.concatenate([self.g_lo, np.minimum(lo, y)])
        self.g_up = np.concatenate([self.g_up, np.maximum(up, y)])
        tol = self.solver.feasibility_tol
        self._g_lo_tol = self.g_lo - tol * (1 + np.abs(self.g_lo))
        self._g_up_tol = self.g_up + tol * (1 + np.abs(self.g_up))

    def _restrict_nullspace(self, E: np.ndarray) -> None:
        EZ = E @ self.Z
        if EZ.shape[1] == 0:
            return
        _, s, Vt = np.linalg.svd(EZ, full_matrices=True)
        self.Z = self.Z @ Vt[self._rank(s) :].T

    # -- the last level ------------------------------------------------------------------------
    def minimise_norm(self, k: int) -> None:
        """Final level: ``min ‖ẏ‖²`` within every lock (docs/cascade.md, as iCAT's damping task)."""
        Z, x = self.Z, self.x
        if Z.shape[1] == 0:
            return
        candidate = x - Z @ (Z.T @ x)
        if self._feasible(candidate, self.G[:0], self.g_lo[:0], self.g_up[:0]):
            self.x = candidate
            return
        M, lo, up = self._locked_rows(Z.shape[1])
        z = solve_dense_qp(
            np.eye(Z.shape[1]), Z.T @ x, M, lo, up, self.solver.backend, self.solver.settings, k
        )
        self.qp_calls += 1
        self.x = x + Z @ z


#: Rows whose unit directions agree to this (|cos| ≥ 1 − PARALLEL_TOL) are merged.
PARALLEL_TOL = 1e-12


def _merge_parallel_rows(M, lo, up, r):
    """Merge locked rows that the projection made parallel into one row per direction.

    ``lo ≤ M z ≤ up`` is first scaled to unit rows; rows with the same direction (or the
    opposite one) are replaced by a single row with the intersected interval. The feasible set
    is unchanged, and the degenerate pairs that make backends fail disappear (in a 1-D
    nullspace every row becomes one interval).
    """
    if M.shape[0] < 2:
        return M, lo, up
    norms = np.linalg.norm(M[:, :r], axis=1)
    M, lo, up = M / norms[:, None], lo / norms, up / norms
    cos = M[:, :r] @ M[:, :r].T
    parallel = np.abs(cos) >= 1 - PARALLEL_TOL
    rep = np.argmax(parallel, axis=1)  # first row of each row's direction class
    if np.all(rep == np.arange(rep.size)):
        return M, lo, up
    sign = np.sign(cos[np.arange(rep.size), rep])
    # Express every interval along its representative's direction, then intersect per class.
    lo_rep = np.where(sign > 0, lo, -up)
    up_rep = np.where(sign > 0, up, -lo)
    keep = np.unique(rep)
    lo_out = np.full(rep.size, -np.inf)
    up_out = np.full(rep.size, np.inf)
    np.maximum.at(lo_out, rep, lo_rep)
    np.minimum.at(up_out, rep, up_rep)
    return M[keep], lo_out[keep], up_out[keep]


def _stack_rows(*blocks):
    """Concatenate ``(M, lower, upper)`` row blocks."""
    return (
        np.vstack([b[0] for b in blocks]),
        np.concatenate([b[1] for b in blocks]),
        np.concatenate([b[2] for b in blocks]),
    )
