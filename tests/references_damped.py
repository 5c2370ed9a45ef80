"""An independent reference for the damped cascade (docs/cascade.md, "Damping"); no hqp import.

The definition it implements, level by level from ``x = 0`` (``x`` the point after the levels
above), with every higher level locked — rows with a non-zero optimal slack pinned at their
value, the others kept as inequalities ``l ≤ a·ẏ ≤ u`` (bounds widened to the value reached):

* a **damped** level (it has equality rows — equality tasks or ``lower == upper`` rows — and
  ``μ > 0``) moves to the unique minimiser of ``‖w‖² + μ‖ẏ − x‖²``;
* an **undamped** level (no equality row, or ``μ = 0``) moves to the point of its optimal face
  closest to ``x`` (the ``μ → 0`` limit of the damped step);
* a final stage minimises ``‖ẏ‖²`` within every lock.

Each step is solved in the full space ``(ẏ, w)`` by quadprog (Goldfarb–Idnani dual active set,
a method that shares nothing with hqp's cascade), whose Hessians here are positive definite:
the damped step directly; the undamped level in two stages — its optimal slacks by proximal
point iterations ``min ‖w‖² + δ‖ẏ − ẏ_j‖²`` (which converge to an optimum of the level), then
``min ‖ẏ − x‖²`` with those slacks fixed. Locked equality rows enter as an orthonormal basis of
their row space (SVD), so dependent locks are no problem.
"""

from __future__ import annotations

import numpy as np
import quadprog

RANK_RTOL = 1e-9  #: singular values of locked rows below this (relative) are zero
PIN_TOL = 1e-9  #: a slack above this times (1 + ‖ẏ‖) pins its row for the levels below
PROX_DELTA = 1e-3  #: proximal weight of the undamped levels' first stage
#: Locked inequality bounds widened by these (times 1 + ‖x‖), tried in turn: the locks of
#: several levels often meet at one point (a degenerate vertex), which quadprog's dual active
#: set may call "inconsistent". The answer moves by the same order, far below what is judged.
LOCK_SLACKS = (1e-11, 1e-10, 1e-9)
PROX_STEPS = 400  #: proximal iterations (stopped earlier once ẏ moves by < 1e-14)


class _Locks:
    def __init__(self, n: int):
        self.n = n
        self.E, self.e = np.zeros((0, n)), np.zeros(0)
        self.G, self.glo, self.gup = np.zeros((0, n)), np.zeros(0), np.zeros(0)

    def equality_basis(self):
        """``(V, c)``: ``V ẏ = c`` equivalent to ``E ẏ = e``, ``V`` with orthonormal rows."""
        if self.E.shape[0] == 0:
            return np.zeros((0, self.n)), np.zeros(0)
        U, s, Vt = np.linalg.svd(self.E, full_matrices=False)
        r = int((s > RANK_RTOL * max(1.0, s[0])).sum())
        return Vt[:r], (U[:, :r].T @ self.e) / s[:r]


def _split(A, lo, up):
    eq = lo == up
    ineq = ~eq & (np.isfinite(lo) | np.isfinite(up))
    return A[eq], lo[eq], A[ineq], lo[ineq], up[ineq]


def _qp(H, q, Aeq, beq, Ain, bin_):
    """``min ½vᵀHv + qᵀv`` s.t. ``Aeq v = beq``, ``Ain v ≥ bin`` (quadprog)."""
    finite = np.isfinite(bin_)  # a side at −∞ constrains nothing
    Ain, bin_ = Ain[finite], bin_[finite]
    C = np.vstack([Aeq, Ain]).T
    b = np.concatenate([beq, bin_])
    return quadprog.solve_qp(H, -q, C, b, Aeq.shape[0])[0]


def _step(locks: _Locks, Ae, be, C, lo, up, x, mu, w_fixed=None):
    """One quadprog solve in ``v = (ẏ, w)``: ``½‖Ae ẏ − be‖² + ½‖w‖² + ½μ‖ẏ − x‖²``, or, with
    ``w_fixed = (r*, w*)``, ``½‖ẏ − x‖²`` with the residual and slacks fixed at those values."""
    n, m = x.size, C.shape[0]
    V, c = locks.equality_basis()
    fin_lo, fin_up = np.isfinite(lo), np.isfinite(up)
    rows_lo = np.hstack([C, -np.eye(m)])[fin_lo]
    rows_up = -np.hstack([C, -np.eye(m)])[fin_up]
    Aeq = [np.hstack([V, np.zeros((V.shape[0], m))])]
    beq = [c]
    if w_fixed is None:
        H = np.zeros((n + m, n + m))
        H[:n, :n] = Ae.T @ Ae + mu * np.eye(n)
        H[n:, n:] = np.eye(m)
        q = np.concatenate([-Ae.T @ be - mu * x, np.zeros(m)])
    else:
        r_opt, w_opt = w_fixed
        H = np.eye(n + m)
        q = np.concatenate([-x, np.zeros(m)])
        Aeq += [
            np.hstack([Ae, np.zeros((Ae.shape[0], m))]),
            np.hstack([np.zeros((m, n)), np.eye(m)]),
        ]
        beq += [be + r_opt, w_opt]
    Gv = np.hstack([locks.G, np.zeros((locks.G.shape[0], m))])
    Ain = np.vstack([rows_lo, rows_up, Gv, -Gv])
    Aeq_m, beq_v = np.vstack(Aeq), np.concatenate(beq)
    if w_fixed is not None:  # equality rows of Ae: an orthonormal basis of their span too
        Aeq_m, beq_v = _independent(Aeq_m, beq_v)
    for widen in LOCK_SLACKS:
        slack = widen * (1.0 + np.linalg.norm(x))
        bin_ = np.concatenate([lo[fin_lo], -up[fin_up], locks.glo - slack, -locks.gup - slack])
        try:
            v = _qp(H, q, Aeq_m, beq_v, Ain, bin_)
            return v[:n], v[n:]
        except ValueError:  # quadprog: "constraints are inconsistent" at a degenerate vertex
            continue
    raise ValueError("reference: quadprog failed at every lock slack")


def _independent(A, b):
    if A.shape[0] == 0:
        return A, b
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    r = int((s > RANK_RTOL * max(1.0, s[0])).sum())
    return Vt[:r], (U[:, :r].T @ b) / s[:r]


def _lock(locks: _Locks, Ae, C, lo, up, y):
    yc = C @ y
    w = yc - np.clip(yc, lo, up)
    pin = np.abs(w) > PIN_TOL * (1.0 + np.linalg.norm(y))
    locks.E = np.vstack([locks.E, Ae, C[pin]])
    locks.e = np.concatenate([locks.e, Ae @ y, yc[pin]])
    locks.G = np.vstack([locks.G, C[~pin]])
    locks.glo = np.concatenate([locks.glo, np.minimum(lo[~pin], yc[~pin])])
    locks.gup = np.concatenate([locks.gup, np.maximum(up[~pin], yc[~pin])])


def damped_cascade(levels, mu: float) -> np.ndarray:
    """``ẏ`` of the damped cascade of ``levels`` (``[(A, lower, upper), ...]``) with weight μ."""
    n = np.atleast_2d(levels[0][0]).shape[1]
    locks, x = _Locks(n), np.zeros(n)
    for A, lo, up in levels:
        if locks.equality_basis()[0].shape[0] == n:  # no freedom left: nothing moves
            continue
        A = np.atleast_2d(np.asarray(A, float))
        lo, up = np.asarray(lo, float), np.asarray(up, float)
        Ae, be, C, clo, cup = _split(A, lo, up)
        if Ae.shape[0] and mu > 0:
            y, _ = _step(locks, Ae, be, C, clo, cup, x, mu)
        else:
            y = x.copy()
            for _ in range(PROX_STEPS):  # proximal point: converges to an optimum of the level
                y_new, _ = _step(locks, Ae, be, C, clo, cup, y, PROX_DELTA)
                done = np.linalg.norm(y_new - y) <= 1e-14 * (1.0 + np.linalg.norm(y))
                y = y_new
                if done:
                    break
            yc = C @ y
            fixed = (Ae @ y - be, yc - np.clip(yc, clo, cup))
            y, _ = _step(locks, Ae, be, C, clo, cup, x, 0.0, w_fixed=fixed)
        _lock(locks, Ae, C, clo, cup, y)
        x = y
    V, c = locks.equality_basis()
    if V.shape[0] == n:
        return x
    Gv, slack = locks.G, LOCK_SLACKS[0] * (1.0 + np.linalg.norm(x))
    return _qp(
        np.eye(n),
        np.zeros(n),
        V,
        c,
        np.vstack([Gv, -Gv]),
        np.concatenate([locks.glo - slack, -locks.gup - slack]),
    )
