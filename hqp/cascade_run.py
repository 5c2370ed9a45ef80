"""The level loop of the cascade (docs/cascade.md, docs/numerics.md): state of one solve.

Row scale never enters a decision: every level row is divided by its norm first (the slack of
``â ẏ ∈ [l̂, û]`` is the slack of ``a ẏ ∈ [l, u]`` divided by ``‖a‖``), rank decisions use
singular values of such unit-row matrices, and feasibility / activity tests compare a unit
row's violation with ``‖ẏ‖`` (the scale of its round-off; a "free" bound of 1e12 must
not loosen the tests of the rows near it). Only the objective keeps the row norms, as weights.
"""

from __future__ import annotations

import numpy as np

from .hierarchy import StackedLevel
from .level_qp import solve_level_qp
from .lsi import LsiProblem, graded_lstsq, row_norms
from .min_change import minimum_change
from .numerics import numerical_rank
from .tasks import interval_residual

#: A level QP whose answer leaves less than this fraction of its starting residual is posed
#: again around the answer and solved once more (iterative refinement, see ``_level_qp``).
#: 1: after any progress (1e-3 gave the same answers on the fuzz classes and no speed-up).
REFINE_RATIO = 1.0


class _Run:
    """State of one cascade: current solution, locked nullspace basis, locked inequalities.

    ``G`` holds the locked inequality rows with unit norm, ``g_lo ≤ G ẏ ≤ g_up``.
    """

    def __init__(self, solver, n: int):
        self.solver = solver
        self.num = solver.numerics
        self.x = np.zeros(n)
        self.Z = np.eye(n)
        self.G = np.zeros((0, n))
        self.g_lo = np.zeros(0)
        self.g_up = np.zeros(0)
        self.qp_calls = 0
        self.fallbacks: dict[int, str] = {}
        self.dropped: dict[int, int] = {}

    # -- a level -------------------------------------------------------------------------------
    def solve_level(self, k: int, level: StackedLevel) -> str:
        """Solve level ``k`` (1-based) and lock it; returns its status string."""
        if level.m == 0:
            return "empty"
        if self.Z.shape[1] == 0:
            return "locked"
        rows = _UnitRows(level)
        dropped_before = dict(self.dropped)
        candidate, basis = self._closed_form(k, rows)
        self.dropped, dropped_closed_form = dropped_before, self.dropped
        if self._feasible(candidate, rows.C, rows.c_lo, rows.c_up):
            self.dropped = dropped_closed_form
            self.x = candidate
            if basis is not None:
                self.Z = self.Z @ basis
            self._lock_inequalities(rows.C, rows.c_lo, rows.c_up)
            return "closed-form"
        moved = self._level_qp(k, rows)
        self._lock(k, rows)
        return "qp" if moved else "locked"

    def _closed_form(self, k: int, rows: _UnitRows):
        """Least-squares step of the equality rows in ``Z`` and the nullspace that remains."""
        E, x, Z = rows.E, self.x, self.Z
        if E.shape[0] == 0:
            return x, None
        r = rows.e_target - E @ x  # residual of unit rows
        if self.solver.damping > 0:
            return self._damped_step(rows, r)
        U, s, Vt = np.linalg.svd(E @ Z, full_matrices=True)
        rank = self._rank(k, s)
        if rank == E.shape[0]:  # independent rows: the exact solve, whatever their weights
            t = U[:, :rank].T @ r
        else:  # dependent rows: weighted least squares, row-wise stable
            w = rows.e_norm
            t = graded_lstsq(w[:, None] * U[:, :rank], w * r, self.num.lstsq_rcond)
        step = Vt[:rank].T @ (t / s[:rank])
        return x + Z @ step, Vt[rank:].T

    def _damped_step(self, rows, r):
        """``min ‖w‖² + μ‖Δẏ‖²`` on the rows with their own norms (missions' damping)."""
        Er, rr = rows.E * rows.e_norm[:, None], r * rows.e_norm
        U, s, Vt = np.linalg.svd(Er @ self.Z, full_matrices=True)
        rank = numerical_rank(s, self.num.rank_tol)
        s, mu = s[:rank], self.solver.damping
        step = Vt[:rank].T @ ((U[:, :rank].T @ rr) * (s / (s * s + mu)))
        return self.x + self.Z @ step, Vt[rank:].T

    def _rank(self, k: int, s: np.ndarray) -> int:
        """Numerical rank of unit rows projected on ``Z``; counts directions dropped.

        The reference is the unprojected rows' scale (1: they are unit rows), not the largest
        projected singular value: rows that lie in the locked span project to round-off, and
        those singular values must count as zero however they compare with each other.
        """
        if s.size == 0:
            return 0
        ref = max(1.0, float(s[0]))
        rank = int((s > self.num.rank_tol * ref).sum())
        dropped = int(((s <= self.num.rank_tol * ref) & (s > self.num.roundoff_tol * ref)).sum())
        if dropped:
            self.dropped[k - 1] = self.dropped.get(k - 1, 0) + dropped
        return rank

    def _feasible(self, x, C, c_lo, c_up) -> bool:
        """Does ``x`` meet the unit rows ``C`` and every locked inequality (relative test)?"""
        scale = _norm(x)
        return _within(C @ x, c_lo, c_up, self.num.feasibility_tol, scale) and _within(
            self.G @ x, self.g_lo, self.g_up, self.num.feasibility_tol, scale
        )

    # -- the level QP --------------------------------------------------------------------------
    def _level_qp(self, k: int, rows: _UnitRows) -> bool:
        """Level QP in ``v = (u, s)`` (module docstring of hqp.level_qp); False if no freedom.

        When the answer cancels most of the level's starting residual (by more than
        ``REFINE_RATIO``), the QP is posed again around the answer and solved once more
        (iterative refinement): the certificate of the first round is relative to the large
        starting residual, the second round's to the small final one.

        Every step of the level (both rounds and the minimum change) is accumulated in the
        coordinates ``v`` of the problem posed at the level's start, and ``ẏ`` is formed once,
        at the end. An intermediate answer may lie far out along a direction the rows barely
        see (``‖ẏ‖`` 1e5 → 4e8 on a near-singular stack, before the minimum change brings it
        back): forming ``ẏ`` there rounds it by ``eps · 4e8`` in *every* direction, and the
        higher levels' locks came out violated by 1e-7 (docs/numerics.md, §2 step 6). In
        ``v`` the same excursion costs ``eps · ‖u‖`` along directions the rows see with
        weight ``σ · (1/σ) = 1``.
        """
        Zr = self._relevant_basis(k, rows)
        if Zr.shape[1] == 0:  # nothing this level can move: no QP with no variables
            return False
        T, inv_sigma = self._scaled_basis(Zr, rows)
        damped = self._damped(rows)
        base, v0 = self._pose(T, inv_sigma, rows)
        problem, start, v = base, v0, np.zeros_like(v0)
        reasons = []
        for _ in range(2):
            answer = solve_level_qp(problem, start, self.solver, k)
            self.qp_calls += answer.qp_calls
            if answer.fallback:
                reasons.append(answer.fallback)
            v = v + answer.v
            start_residual = float(np.linalg.norm(problem.f))
            left = float(np.linalg.norm(problem.E @ answer.v - problem.f))
            if damped or not left < REFINE_RATIO * start_residual:
                break
            problem, start = _shifted(base, v), np.zeros_like(v)
        if not damped:  # a damped level's optimum is unique: nothing to choose
            v, reason = minimum_change(base, inv_sigma, v, self.num)
            if reason:
                reasons.append(reason)
        self.x = self.x + T @ v[: T.shape[1]]
        if reasons:
            self.fallbacks[k - 1] = "; ".join(reasons)
        return True

    def _damped(self, rows: _UnitRows) -> bool:
        """Is the level damped? Those with equality rows, when ``damping > 0`` (docs/cascade.md)."""
        return self.solver.damping > 0 and rows.E.shape[0] > 0

    def _pose(self, T: np.ndarray, inv_sigma: np.ndarray, rows: _UnitRows):
        """The level's :class:`LsiProblem` around the current ``x`` and its feasible start."""
        x, E, C = self.x, rows.E, rows.C
        r, mc = T.shape[1], C.shape[0]
        blocks = [np.hstack([(E * rows.e_norm[:, None]) @ T, np.zeros((E.shape[0], mc))])]
        f = [(rows.e_target - E @ x) * rows.e_norm]
        if self._damped(rows):  # μ‖Δẏ‖² = μ‖Σ⁻¹u‖²
            blocks.append(
                np.hstack([np.sqrt(self.solver.damping) * np.diag(inv_sigma), np.zeros((r, mc))])
            )
            f.append(np.zeros(r))
        blocks.append(np.hstack([np.zeros((mc, r)), np.diag(rows.c_norm)]))
        f.append(np.zeros(mc))
        E, f_vec = np.vstack(blocks), np.concatenate(f)
        e_scale = float(row_norms(E).max()) if E.size else 1.0
        E, f_vec = E / e_scale, f_vec / e_scale  # objective times a constant: same minimiser
        y = C @ x
        s0 = interval_residual(y, rows.c_lo, rows.c_up)
        lvl = np.hstack([C @ T, -np.eye(mc)])
        lvl_norm = row_norms(lvl)
        M_lock, lo_lock, up_lock = self._locked_rows(T, r + mc)
        M = np.vstack([M_lock, lvl / lvl_norm[:, None]])
        lo = np.concatenate([lo_lock, (rows.c_lo - y) / lvl_norm])
        up = np.concatenate([up_lock, (rows.c_up - y) / lvl_norm])
        problem = LsiProblem(E, f_vec, M, lo, up, _norm(x))
        return problem, np.concatenate([np.zeros(r), s0])

    def _relevant_basis(self, k: int, rows: _UnitRows) -> np.ndarray:
        """Orthonormal basis of the free directions this level's rows or the locks can see.

        Directions of ``Z`` that nothing touches are flat: a backend may return anything along
        them. Leaving them out loses nothing (the step there is zero, the minimum change).
        """
        R = np.vstack([rows.E, rows.C, self.G]) @ self.Z
        norms = row_norms(R)
        R = R[norms > self.num.rank_tol]
        if R.shape[0] == 0:
            return self.Z[:, :0]
        R = R / row_norms(R)[:, None]
        _, s, Vt = np.linalg.svd(R, full_matrices=False)
        rank = int((s > self.num.rank_tol * max(1.0, s[0])).sum())
        return self.Z @ Vt[:rank].T

    def _scaled_basis(self, Zr: np.ndarray, rows: _UnitRows):
        """``Zr V Σ⁻¹`` from the SVD ``U Σ Vᵀ`` of the rows this level sees, and ``Σ⁻¹``.

        In these coordinates the level's and the locked unit rows form a matrix with
        orthonormal columns: a direction the rows barely see (σ = 1e-6, a near-singular
        Jacobian) is as long as any other, so the backends' tolerances and the KKT
        certificate weigh every direction alike instead of overlooking the weak one.
        """
        R = np.vstack([rows.E, rows.C, self.G]) @ Zr
        _, s, Vt = np.linalg.svd(R, full_matrices=False)
        inv_sigma = 1.0 / s
        return Zr @ (Vt.T * inv_sigma), inv_sigma

    def _locked_rows(self, Zr: np.ndarray, width: int):
        """Locked inequalities in the coordinates ``z`` of ``Zr`` (padded to ``width``), unit rows.

        Rows whose projection vanishes are constant and dropped; bounds include ``z = 0`` (at
        most the sub-tolerance violation a backend left, widened when locked), so the QP is
        feasible; rows the projection makes parallel are merged (a degenerate pair of them is
        what active-set backends declare inconsistent).
        """
        GZ = self.G @ Zr
        norms = row_norms(GZ)
        keep = norms > self.num.rank_tol
        GZ, norms = GZ[keep] / norms[keep, None], norms[keep]
        g = self.G[keep] @ self.x
        lo = np.minimum(self.g_lo[keep] - g, 0.0) / norms
        up = np.maximum(self.g_up[keep] - g, 0.0) / norms
        M = np.zeros((GZ.shape[0], width))
        M[:, : GZ.shape[1]] = GZ
        return _merge_parallel_rows(M, lo, up, GZ.shape[1], self.num.parallel_tol)

    # -- locks ---------------------------------------------------------------------------------
    def _lock(self, k: int, rows: _UnitRows) -> None:
        """Lock the level at ``x``: pinned rows into ``Z``, the others into ``G``."""
        y = rows.C @ self.x
        w = interval_residual(y, rows.c_lo, rows.c_up)
        scale = _norm(self.x)
        pinned = np.abs(w) > self.num.active_tol * scale
        self._restrict_nullspace(k, np.vstack([rows.E, rows.C[pinned]]))
        free = ~pinned
        self._lock_inequalities(rows.C[free], rows.c_lo[free], rows.c_up[free])

    def _lock_inequalities(self, C, lo, up) -> None:
        """Keep unit rows met with zero slack as inequalities, bounds widened to the value."""
        if C.shape[0] == 0:
            return
        y = C @ self.x
        self.G = np.vstack([self.G, C])
        self.g_lo = np.concatenate([self.g_lo, np.minimum(lo, y)])
        self.g_up = np.concatenate([self.g_up, np.maximum(up, y)])

    def _restrict_nullspace(self, k: int, E: np.ndarray) -> None:
        if E.shape[0] == 0 or self.Z.shape[1] == 0:
            return
        _, s, Vt = np.linalg.svd(E @ self.Z, full_matrices=True)
        self.Z = self.Z @ Vt[self._rank(k, s) :].T

    # -- the last level ------------------------------------------------------------------------
    def minimise_norm(self, k: int) -> None:
        """Final level: ``min ‖ẏ‖²`` within every lock (docs/cascade.md, iCAT's damping task)."""
        Z, x = self.Z, self.x
        d = Z.shape[1]
        if d == 0:
            return
        candidate = x - Z @ (Z.T @ x)
        if self._feasible(candidate, self.G[:0], self.g_lo[:0], self.g_up[:0]):
            self.x = candidate
            return
        M, lo, up = self._locked_rows(Z, d)
        problem = LsiProblem(np.eye(d), -(Z.T @ x), M, lo, up, _norm(x))
        answer = solve_level_qp(problem, np.zeros(d), self.solver, k)
        self.qp_calls += answer.qp_calls
        if answer.fallback:
            self.fallbacks[k - 1] = answer.fallback
        self.x = x + Z @ answer.v


class _UnitRows:
    """A level's rows divided by their norms: equality rows ``E ẏ = e_target`` (equality tasks
    and ``lower == upper`` rows) and inequality rows ``c_lo ≤ C ẏ ≤ c_up``. Zero rows and rows
    with two infinite bounds constrain nothing and are left out."""

    def __init__(self, level: StackedLevel):
        norms = row_norms(level.J)
        nonzero = norms > 0
        eq = (level.is_equality | (level.lower == level.upper)) & nonzero
        ineq = ~eq & nonzero & (np.isfinite(level.lower) | np.isfinite(level.upper))
        J = level.J
        self.E = J[eq] / norms[eq, None]
        self.e_norm = norms[eq]
        self.e_target = level.lower[eq] / norms[eq]
        self.C = J[ineq] / norms[ineq, None]
        self.c_norm = norms[ineq]
        self.c_lo = level.lower[ineq] / norms[ineq]
        self.c_up = level.upper[ineq] / norms[ineq]


def _shifted(p: LsiProblem, v: np.ndarray) -> LsiProblem:
    """``p`` posed again around its point ``v`` (variable ``Δv = v' − v``), bounds widened to
    hold ``Δv = 0`` (``v`` is feasible to within the tolerance; the round-off stays allowed)."""
    y = p.M @ v
    return LsiProblem(
        p.E,
        p.f - p.E @ v,
        p.M,
        np.minimum(p.lo - y, 0.0),
        np.maximum(p.up - y, 0.0),
        p.offset + float(np.linalg.norm(v)),
    )


def _norm(v: np.ndarray) -> float:
    """‖v‖ without overflow."""
    peak = float(np.abs(v).max()) if v.size else 0.0
    return peak * float(np.linalg.norm(v / peak)) if peak > 0 else 0.0


def _within(y, lo, up, tol, scale) -> bool:
    if y.size == 0:
        return True
    slack = tol * scale
    return not ((y < lo - slack).any() or (y > up + slack).any())


def _merge_parallel_rows(M, lo, up, r, parallel_tol):
    """Merge unit rows that the projection made parallel into one row per direction.

    Parallel means ``‖m_i ∓ m_j‖ ≤ parallel_tol`` (a distance, not ``1 − |cos|``, which
    cannot resolve directions closer than ~1e-8 and would merge the distinct rows of a
    near-singular Jacobian).
    Rows with the same direction (or the opposite one) are replaced by a single row with the
    intersected interval. The feasible set is unchanged, and the degenerate pairs that make
    backends fail disappear (in a 1-D nullspace every row becomes one interval).
    """
    if M.shape[0] < 2:
        return M, lo, up
    D = M[:, None, :r]
    same = np.linalg.norm(D - M[None, :, :r], axis=2) <= parallel_tol
    opposite = np.linalg.norm(D + M[None, :, :r], axis=2) <= parallel_tol
    parallel = same | opposite
    rep = np.argmax(parallel, axis=1)  # first row of each row's direction class
    if np.all(rep == np.arange(rep.size)):
        return M, lo, up
    sign = np.where(same[np.arange(rep.size), rep], 1.0, -1.0)
    lo_rep = np.where(sign > 0, lo, -up)
    up_rep = np.where(sign > 0, up, -lo)
    keep = np.unique(rep)
    lo_out = np.full(rep.size, -np.inf)
    up_out = np.full(rep.size, np.inf)
    np.maximum.at(lo_out, rep, lo_rep)
    np.minimum.at(up_out, rep, up_rep)
    return M[keep], lo_out[keep], up_out[keep]
