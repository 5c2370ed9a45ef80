"""hqp's own exact level solver: least squares under two-sided linear constraints.

Every level QP of the cascade has the form (docs/numerics.md)

    min ½‖E v − f‖²   s.t.   lo ≤ M v ≤ up                                   (LSI)

with unit rows ``M``. This module gives three exact tools on it, all in *factored* form (``E``
itself, never ``EᵀE``, whose condition number is the square of ``E``'s):

* :func:`certify` — the KKT optimality certificate: ``v`` is feasible and the gradient
  ``Eᵀ(Ev − f)`` is a sign-correct combination of the active rows (non-negative least squares,
  so a degenerate vertex passes as soon as one valid multiplier exists). For a convex problem
  this is a proof of optimality.
* :func:`polish` — from an approximate answer (a backend's), guess the active set, solve the
  equality-constrained least squares exactly and certify it.
* :func:`solve` — a primal active-set method from a feasible start (Nocedal & Wright,
  Algorithm 16.3, with Bland's rule against cycling). A least-squares objective is bounded
  below, so each working-set subproblem has a minimiser and the method ends at a certified
  optimum in finitely many steps.

The problem and its working-set minimiser (row-wise stable least squares, one step of
iterative refinement with exact residuals) are :mod:`hqp.lsi`'s.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import nnls

from .lsi import LsiProblem, minimiser_on, refined_minimiser
from .numerics import CascadeNumerics


def active_rows(p: LsiProblem, v: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Rows within ``tol`` of their lower / upper bound at ``v``, relative to each row's own
    round-off scale (:meth:`LsiProblem.own_scale`, as the feasibility test). Relative to
    ``‖v‖``, a lock 1.7e-12 (unit) inside its bound read as active next to the 5e3-long slacks
    of a level's light rows: the level was certified there, the lock kept 1.2e-8 short of the
    bound the optimum holds, and a row of norm 1.7e5 two levels below saw it (fuzz ``scaled``
    1244004337, level 3 wrong on every backend).

    A row is at one bound only, the nearer one, unless ``lo == up`` (an equality: both, any
    sign). An interval narrower than the tolerance is within it of both bounds; taken as at
    both, its multiplier could have either sign (the certificate no longer saw which side the
    objective wants) and a polish held it at its lower bound wherever the answer was: a row of
    norm 3.4e3 with an interval 1.7e-4 wide was moved from its upper bound, where hqp's active
    set had put it, to its lower one, and the level below came out 1.9e-8 too high
    (fuzz ``scaled`` 2213006653; docs/numerics.md §2 step 3)."""
    y = p.M @ v
    scale = tol * p.own_scale(v)
    with np.errstate(invalid="ignore"):  # inf − inf on absent sides: never active
        d_lo, d_up = np.abs(y - p.lo), np.abs(y - p.up)
        at_lo = np.isfinite(p.lo) & (d_lo <= scale)
        at_up = np.isfinite(p.up) & (d_up <= scale)
    both = at_lo & at_up & (p.lo < p.up)
    nearer_up = d_up < d_lo
    return at_lo & ~(both & nearer_up), at_up & ~(both & ~nearer_up)


def certify(p: LsiProblem, v: np.ndarray, num: CascadeNumerics, active_tol: float) -> bool:
    """KKT certificate of ``v``: feasible, and ``∇ = Σ λ_i m_i`` with ``λ ≥ 0`` on rows at their
    lower bound and ``λ ≤ 0`` on rows at their upper bound (any sign on ``lo == up`` rows; a
    narrower interval is at its nearer bound only, :func:`active_rows`).

    The stationarity test is made in Jacobi-scaled variables (each column of ``E`` of unit
    norm): a slack whose objective weight is 1e-12 of the largest still has its gradient
    judged on its own scale, not drowned in the heavy rows' round-off.
    """
    if not np.all(np.isfinite(v)) or not p.feasible(v, num.feasibility_tol):
        return False
    at_lo, at_up = active_rows(p, v, active_tol)
    d = _jacobi(p)
    g = p.gradient(v) / d
    B = np.hstack([p.M[at_lo].T, -p.M[at_up].T]) / d[:, None]
    if B.shape[1] == 0:
        residual = float(np.linalg.norm(g))
    else:
        B = B / np.maximum(np.linalg.norm(B, axis=0), 1e-300)
        residual = float(nnls(B, g, maxiter=50 * B.shape[1] + 100)[1])
    return residual <= _stationarity_tol(p, v, num, d)


def _jacobi(p: LsiProblem) -> np.ndarray:
    """Column norms of ``E`` (1 for columns the objective does not see)."""
    d = np.linalg.norm(p.E, axis=0)
    return np.where(d > 0, d, 1.0)


def _stationarity_tol(p: LsiProblem, v, num: CascadeNumerics, d: np.ndarray) -> float:
    """Accepted stationarity residual in the Jacobi-scaled variables ``d ∘ v``."""
    scaled = LsiProblem(p.E / d, p.f, p.M, p.lo, p.up, p.offset)
    return num.stationarity_tol * scaled.gradient_scale(v * d) + (
        num.roundoff_tol * scaled.gradient_roundoff(v * d)
    )


def polish(p: LsiProblem, v: np.ndarray, num: CascadeNumerics) -> tuple[np.ndarray, bool]:
    """Exact answer on the active set an approximate ``v`` reveals (as OSQP's polishing).

    Each guess of ``num.polish_active_tols`` in turn; returns the first certified point, else
    the best feasible one (``v`` itself when nothing improves on it) and ``False``.
    """
    raw_ok = p.feasible(v, num.feasibility_tol)
    best, best_value = (v, p.objective(v)) if raw_ok else (None, np.inf)
    for tol in num.polish_active_tols:
        at_lo, at_up = active_rows(p, v, tol)
        W = np.flatnonzero(at_lo | at_up)
        beta = np.where(at_lo, p.lo, p.up)[W]
        cand, ok = _certified_minimiser(p, W, beta, v, num)
        if ok:
            return cand, True
        if p.feasible(cand, num.feasibility_tol) and p.objective(cand) < best_value:
            best, best_value = cand, p.objective(cand)
    if raw_ok and certify(p, v, num, num.active_tol):
        return v, True
    return (v if best is None else best), False


def solve(p: LsiProblem, v0: np.ndarray, num: CascadeNumerics) -> tuple[np.ndarray, bool]:
    """Primal active-set method from a feasible ``v0``; returns ``(v, certified)``.

    The working set holds linearly independent active rows with the side they are held at.
    Each step goes to the minimiser on the working set (least squares: it always exists), cut
    by the first blocking row (smallest index on ties: Bland's rule); at a working-set minimiser
    a row whose multiplier has the wrong sign is released (again the smallest index).
    """
    v = v0.copy()
    n = v.size
    side: dict[int, float] = {}  # working row -> the bound it is held at
    at_lo, at_up = active_rows(p, v, num.feasibility_tol)
    for i in np.flatnonzero(at_lo | at_up):
        trial = [*side, int(i)]
        if np.linalg.matrix_rank(p.M[trial], tol=num.rank_tol) == len(trial):
            side[int(i)] = p.lo[i] if at_lo[i] else p.up[i]
    budget = num.max_active_set_iterations * (n + p.M.shape[0] + 1)
    for _ in range(budget):
        W = np.array(sorted(side), dtype=int)
        target = minimiser_on(p, W, np.array([side[i] for i in W]), v, num)
        step = target - v
        if no_gain(p, v, target, num):
            wrong = _wrong_sign_row(p, v, W, side, num)
            if wrong is None:
                wrong = _profitable_release(p, v, W, side, num)
            if wrong is None:
                break
            del side[wrong]
            continue
        alpha, blocking = _ratio_test(p, v, step, W, num)
        v = v + alpha * step
        if blocking is not None:
            row = p.M[blocking]
            side[blocking] = p.up[blocking] if row @ step > 0 else p.lo[blocking]
    return _finished(p, v, side, num)


def _certified_minimiser(p: LsiProblem, W, beta, v, num) -> tuple[np.ndarray, bool]:
    """The minimiser on ``{M_W u = beta}`` and whether it is feasible and certified: the plain
    one where it is, else the refined one (:func:`~hqp.lsi.refined_minimiser`, which costs
    two exactly rounded residuals: only where the plain one fails)."""
    plain = minimiser_on(p, W, beta, v, num)
    if certify(p, plain, num, num.active_tol):  # (the certificate tests feasibility first)
        return plain, True
    exact = refined_minimiser(p, W, beta, plain, num)
    return exact, certify(p, exact, num, num.active_tol)


def _finished(p: LsiProblem, v, side, num) -> tuple[np.ndarray, bool]:
    """The active set's last point ``v`` where it is certified, else its working set's
    minimiser refined (:func:`~hqp.lsi.refined_minimiser`) where that is no worse beyond
    round-off and certified; and whether the point returned is certified."""
    if certify(p, v, num, num.active_tol):
        return v, True
    W = np.array(sorted(side), dtype=int)
    beta = np.array([side[i] for i in W])
    exact = refined_minimiser(p, W, beta, minimiser_on(p, W, beta, v, num), num)
    if no_gain(p, exact, v, num) and certify(p, exact, num, num.active_tol):
        return exact, True
    return v, False


def no_gain(p: LsiProblem, v, target, num) -> bool:
    """Is ``v`` already a minimiser on the working set? True when the subproblem's minimiser
    does not improve on it beyond round-off (a convex objective: equal value means minimiser)."""
    size = _squared_size(p, v)
    gain = p.objective(v) - p.objective(target)
    return gain <= num.lstsq_rcond * p.objective(v) + num.lstsq_rcond**2 * size


def significant_gain(p: LsiProblem, v, better, num) -> bool:
    """Does ``better`` improve on ``v`` by more than the cascade's accuracy (worth reporting)?
    ``stationarity_tol`` relative, or the square of ``feasibility_tol`` times the data size."""
    size = _squared_size(p, v)
    gain = p.objective(v) - p.objective(better)
    return gain > num.stationarity_tol * p.objective(v) + num.feasibility_tol**2 * size


def _squared_size(p: LsiProblem, v) -> float:
    """``(‖E‖ (‖v‖ + offset) + ‖f‖)²``, the data's size at ``v`` (``inf`` past the range of
    doubles: a Python float's ``** 2`` raises there, and the runaway mission q10-large on
    ``cascade-exact`` reached it)."""
    size = float(np.linalg.norm(p.E)) * (float(np.linalg.norm(v)) + p.offset)
    size += float(np.linalg.norm(p.f))
    return size * size


def _wrong_sign_row(p: LsiProblem, v, W, side, num, tol: float | None = None) -> int | None:
    """Smallest working row whose multiplier has the wrong sign beyond ``tol`` (default: the
    stationarity tolerance of :func:`certify`, in Jacobi-scaled variables), or None."""
    rows = _wrong_sign_rows(p, v, W, side, num, tol)
    return rows[0] if rows else None


def _wrong_sign_rows(
    p: LsiProblem, v, W, side, num, tol: float | None, doubtful: bool = False
) -> list[int]:
    if W.size == 0:
        return []
    d = _jacobi(p)
    B = p.M[W].T / d[:, None]
    norms = np.maximum(np.linalg.norm(B, axis=0), 1e-300)
    lam = np.linalg.lstsq(B / norms, p.gradient(v) / d, rcond=None)[0]  # ∇ = Σ λ_i m_i
    if tol is None:
        tol = _stationarity_tol(p, v, num, d)
    out = []
    for i, l_i in zip(W, lam, strict=True):
        if p.lo[i] == p.up[i]:
            continue  # an equality row: any sign
        held_low = side[i] == p.lo[i]
        if (held_low and l_i < -tol) or (not held_low and l_i > tol):
            out.append(int(i))
        elif doubtful and abs(l_i) <= _stationarity_tol(p, v, num, d):
            out.append(int(i))  # a multiplier zero to round-off: its sign is not known
    return out


def _profitable_release(p: LsiProblem, v, W, side, num) -> int | None:
    """A working row whose multiplier has the wrong sign *within* the stationarity tolerance,
    or is zero to it, and whose release lowers the objective by more than round-off
    (:func:`no_gain`), or None.

    The multiplier test is normwise: when the objective weighs a slack 1e-8 of another, a wrong
    sign of the light one's multiplier hides in the heavy one's round-off, and the level stops
    1 % above its optimum (fuzz class ``scaled``). The objective itself is the exact judge: the
    row is released only when the working-set minimiser without it leaves the row's bound
    inward and is significantly better. A multiplier within the tolerance of zero has no known
    sign at all: a row held at its lower bound with a multiplier of 6e-18 (of a gradient of
    4e-9, the round-off of the objective's other rows) was kept, while holding it at its upper
    bound lowered the level by 22 % (fuzz ``scaled`` 2512007544: level 2 2.7e-7 for 2.1e-7,
    every backend); so those rows are tried too.
    """
    for i in _wrong_sign_rows(p, v, W, side, num, 0.0, doubtful=True):
        rest = W[W != i]
        target = minimiser_on(p, rest, np.array([side[j] for j in rest]), v, num)
        inward = p.M[i] @ (target - v)
        if (inward > 0) != (side[i] == p.lo[i]):
            continue
        if not no_gain(p, v, target, num):
            return i
    return None


def _ratio_test(p: LsiProblem, v, step, W, num) -> tuple[float, int | None]:
    """Largest ``α ≤ 1`` keeping ``v + α step`` feasible, and the row that blocks it."""
    y, dy = p.M @ v, p.M @ step
    free = np.ones(p.M.shape[0], dtype=bool)
    free[W] = False
    # A row is moved by the step unless its change is round-off of its *own* terms: a step
    # 1e8 long in a light slack (weight 1e-10 of its level's heaviest row) leaves the rows
    # that do not contain that slack moving by 1e-8, which is real — judged against ‖step‖,
    # they went unchecked and the higher levels' locks were stepped through (fuzz `scaled`).
    moving = free & (np.abs(dy) > num.lstsq_rcond * (np.abs(p.M) @ np.abs(step)))
    alpha, blocking = 1.0, None
    with np.errstate(invalid="ignore", divide="ignore"):
        room = np.where(dy > 0, p.up - y, p.lo - y) / dy
    for i in np.flatnonzero(moving & np.isfinite(room)):
        a = max(float(room[i]), 0.0)
        if a < alpha:
            alpha, blocking = a, int(i)
    return alpha, blocking
