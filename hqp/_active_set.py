"""The active-set pieces of the compiled cascade kernel (docs/performance.md, hqp/_kernel.py).

A level's working set ``(side, gs)`` names, for each inequality row, the piece of
``dist²(J_i ẏ, [l_i, u_i])`` it is on (−1 below ``l``, +1 above ``u``, 0 inside) and, for each
locked inequality, whether it is held at a bound. On a working set the level is an
equality-constrained least squares (:func:`_eqp`); :func:`_certified` is its KKT test and
:func:`hqp._primal_set._primal_active_set` the classical primal active-set method that finds
a working set when the previous step's is not certified.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _jit_cache
from ._linalg import (
    back_substitution,
    dropped_directions,
    forward_substitution_transposed,
    kept_pivot_ratio,
    min_norm_lstsq,
    pivoted_qr,
)

#: A working-set step shorter than this (relative to ``1 + ‖z‖∞ + ‖w‖∞``) counts as none: the
#: point is stationary on its working set and the multipliers decide (round-off in the
#: equality-constrained solves is ~1e-13 on ill-conditioned levels).
STATIONARY_STEP = 1e-11
#: Proximal weight ε of the primal active set's working-set solves (see :func:`_eqp`); its bias
#: on a level optimum is ``O(ε‖Δz‖²)`` at most, and nil at the final, stationary point.
PROXIMAL_EPS = 1e-12


@njit(cache=True)
def _norm(y):  # pragma: no cover - compiled
    """``‖y‖`` (the scale of the round-off of ``J_i y``: docs/numerics.md §1). A loop: the
    numbers of ``np.sqrt(np.sum(y**2))`` (the same squares summed in order) without its
    temporary array."""
    s = 0.0
    for v in y:
        s += v * v
    return np.sqrt(s)


@njit(cache=True)
def _row_norm(J, i):  # pragma: no cover - compiled
    s = 0.0
    for c in range(J.shape[1]):
        s += J[i, c] * J[i, c]
    return np.sqrt(s)


@njit(cache=True)
def _tol(tol, J, i, y_norm):  # pragma: no cover - compiled
    """``tol · ‖J_i‖ · ‖ẏ‖``: the numpy cascade's test of unit rows against ``tol · ‖ẏ‖``
    (docs/numerics.md §1) on the kernel's rows with their own norms. Bounds do not enter it."""
    return tol * _row_norm(J, i) * y_norm


@njit(cache=True)
def _row_dot(J, i, y):  # pragma: no cover - compiled
    s = 0.0
    for c in range(J.shape[1]):
        s += J[i, c] * y[c]
    return s


@njit(cache=True)
def _rows_times(J, rows, Z):  # pragma: no cover - compiled
    """``J[rows] @ Z``, each entry summed over ``t`` in order; four columns per pass over the
    row (independent sums instead of one dependent chain: the same numbers, tested bit for bit
    in tests/test_linalg_loops.py)."""
    r = Z.shape[1]
    out = np.zeros((rows.size, r))
    for a in range(rows.size):
        i = rows[a]
        c = 0
        while c + 4 <= r:
            s0 = s1 = s2 = s3 = 0.0
            for t in range(J.shape[1]):
                v = J[i, t]
                s0 += v * Z[t, c]
                s1 += v * Z[t, c + 1]
                s2 += v * Z[t, c + 2]
                s3 += v * Z[t, c + 3]
            out[a, c] = s0
            out[a, c + 1] = s1
            out[a, c + 2] = s2
            out[a, c + 3] = s3
            c += 4
        while c < r:
            s = 0.0
            for t in range(J.shape[1]):
                s += J[i, t] * Z[t, c]
            out[a, c] = s
            c += 1
    return out


@njit(cache=True)
def _restrict(J, rows, Z, rank_tol, roundoff_tol):  # pragma: no cover - compiled
    """``(Z N, dropped, ratio)``: ``N`` an orthonormal basis of the nullspace of ``J[rows] Z``
    (rank decided on unit rows: scale never enters a rank decision), the number of directions
    dropped below ``rank_tol`` (:func:`hqp._linalg.dropped_directions`) and the smallest kept
    direction's :func:`hqp._linalg.kept_pivot_ratio`."""
    if rows.size == 0 or Z.shape[1] == 0:
        return Z, 0, 1.0
    JZ = _rows_times(J, rows, Z)
    for a in range(rows.size):
        nrm = _row_norm(J, rows[a])
        if nrm > 0.0:
            JZ[a] /= nrm
    Q, R, _, k = pivoted_qr(JZ.T.copy(), rank_tol)
    dropped = 0
    if k < min(rows.size, Z.shape[1]):
        dropped = dropped_directions(JZ, rank_tol, roundoff_tol)
    return Z @ np.ascontiguousarray(Q[:, k:]), dropped, kept_pivot_ratio(R, k)


@njit(cache=True)
def _locks_feasible(J, y, gidx, ng, glo, gup, tol):  # pragma: no cover - compiled
    yn = _norm(y)
    for a in range(ng):
        i = gidx[a]
        v = _row_dot(J, i, y)
        # the tolerance (a row norm) only for a row outside its bounds at all: fast path
        if (v < glo[i] and v < glo[i] - _tol(tol, J, i, yn)) or (
            v > gup[i] and v > gup[i] + _tol(tol, J, i, yn)
        ):
            return False
    return True


@njit(cache=True)
def _gradient_scale(
    B, res, rhs, norms, z, mu, offset, rank_tol, roundoff_tol, dual_tol
):  # pragma: no cover - compiled
    """The size :func:`_eq_lstsq`'s stationarity and multiplier tests (at ``DUAL_TOL``) are
    relative to: the largest over variables ``j`` of the gradient's terms
    ``T_j = Σ_i |B_ij r_i| + μ|z_j|``, plus two absolute allowances over ``DUAL_TOL``: the
    gradient's round-off ``ROUNDOFF_TOL · (S_j + R_j)`` — ``S_j = Σ_i |B_ij| (|rhs_i| +
    ‖J_i‖ ‖z‖)`` the size of the residuals' terms, ``R_j = Σ_i |B_ij| ‖J_i‖ offset`` that of
    taking them at a point of size ``offset`` (``‖ẏ‖``; the numpy certificate's ``‖E‖² ‖ẏ‖``
    term) — and what the directions the rank decision drops leave in it,
    ``D = rank_tol · Σ_i ‖J_i‖ |r_i|`` (a violated row the locks leave no freedom to has ``B``
    of round-off size, and its gradient is round-off too: 1e-17 on the mission
    q1-3-position-above-ha). Relative throughout: before, a floor of 1 made the tests
    absolute, and on a level whose gradient terms were 1e-9 a point 1.5× above the level's
    optimum (8e-11 in ‖w‖², within the criterion) was certified and the level below came out
    7× off (fuzz ``scaled`` 1232003733)."""
    zn = _norm(z)
    dropped = 0.0
    for i in range(B.shape[0]):
        dropped += norms[i] * abs(res[i])
    dropped *= rank_tol
    scale = 1e-300
    for j in range(B.shape[1]):
        t = mu * abs(z[j])
        size = 0.0
        for i in range(B.shape[0]):
            t += abs(B[i, j] * res[i])
            size += abs(B[i, j]) * (abs(rhs[i]) + norms[i] * (zn + offset))
        scale = max(scale, t + (roundoff_tol * size + dropped) / dual_tol)
    return scale


@njit(cache=True)
def _eq_lstsq(
    B, rhs, norms, E, e, mu, rank_tol, offset, roundoff_tol, dual_tol
):  # pragma: no cover - compiled
    """``min ½‖B z − rhs‖² + ½μ‖z‖²`` s.t. ``E z = e`` (min-norm); returns ``(z, ν, gap, scale)``.

    ``norms``: the norms of the rows ``B`` was projected from; the rank of ``B`` is decided on
    ``B / norms`` (a row of norm 1e-6 next to rows of norm 1e3 is not "dependent").

    ``E = Q R Πᵀ``-factorized through ``Eᵀ``: ``z = z_p + N u`` with ``z_p`` the min-norm
    particular solution and ``N`` the nullspace basis; ``ν`` solves ``Eᵀ ν = ∇`` on the pivot
    rows (zero on dependent ones); ``gap`` is the largest of the stationarity residual
    ``‖∇ − Eᵀν‖∞`` (relative to :func:`_gradient_scale`, the ``scale`` returned, by which the
    multipliers are judged too) and the inconsistency ``‖E z − e‖∞``.
    """
    r = B.shape[1]
    p = E.shape[0]
    nu = np.zeros(p)
    if p > 0:
        Q, R, perm, k = pivoted_qr(E.T.copy(), rank_tol)
        ep = np.empty(p)
        for i in range(p):
            ep[i] = e[perm[i]]
        y = forward_substitution_transposed(R, ep, k)
        zp = np.ascontiguousarray(Q[:, :k]) @ y
        N = np.ascontiguousarray(Q[:, k:])
    else:
        Q = np.eye(r)
        R = np.zeros((0, 0))
        perm = np.zeros(0, dtype=np.int64)
        k = 0
        zp = np.zeros(r)
        N = np.eye(r)
    u, _, _ = min_norm_lstsq(B @ N, rhs - B @ zp, mu, rank_tol, norms)
    z = zp + N @ u
    res = B @ z - rhs
    g = B.T @ res + mu * z
    scale = _gradient_scale(B, res, rhs, norms, z, mu, offset, rank_tol, roundoff_tol, dual_tol)
    gap = 0.0
    if k > 0:
        Q1 = np.ascontiguousarray(Q[:, :k])
        d = Q1.T @ g
        nk = back_substitution(R, d, k)
        for j in range(k):
            nu[perm[j]] = nk[j]
        stat = g - Q1 @ d
        viol = E @ z - e
        for i in range(p):
            gap = max(gap, abs(viol[i]))
    else:
        stat = g
    for j in range(r):
        gap = max(gap, abs(stat[j]) / scale)
    return z, nu, gap, scale


@njit(cache=True)
def _least_squares_rows(J, lo, up, kind, a, b, side, x, Z, final):  # pragma: no cover
    """Rows ``B = J_S Z``, ``rhs = target − J_S x`` of the guess's least-squares pieces, and
    the norms ``‖J_i‖`` of those rows (every rank decision is made on unit rows)."""
    r = Z.shape[1]
    if final:  # min ‖ẏ‖² over x + Z z  ⇔  min ‖z + Zᵀx‖² (Z orthonormal)
        return np.eye(r), -(Z.T @ x), np.ones(r)
    rows = np.empty(b - a, dtype=np.int64)
    target = np.empty(b - a)
    nb = 0
    for i in range(a, b):
        s = side[i - a]
        if kind[i] <= 1 or (kind[i] == 2 and s != 0):
            rows[nb] = i
            target[nb] = up[i] if (kind[i] == 2 and s > 0) else lo[i]
            nb += 1
    B = _rows_times(J, rows[:nb], Z)
    rhs = np.empty(nb)
    norms = np.empty(nb)
    for t in range(nb):
        rhs[t] = target[t] - _row_dot(J, rows[t], x)
        nrm = _row_norm(J, rows[t])
        norms[t] = nrm if nrm > 0.0 else 1.0
    return B, rhs, norms


@njit(cache=True)
def _eqp(
    J, lo, up, kind, a, b, x, Z, mu, gidx, ng, glo, gup, GZ, gn, gx, side, gs, tols, final, eps,
    center,
):  # pragma: no cover - compiled  # fmt: skip
    """Equality-constrained least squares of the working set ``(side, gs)``, plus the proximal
    term ``½ε‖z − center‖²`` (ε = 0: the min-norm solution).

    Returns ``(z, ν, gap, scale)`` with ``ν`` per lock (0 for locks not held); see
    :func:`_eq_lstsq`. Held locks enter as unit rows (``E = GZ/‖GZ‖``). The proximal term is
    folded in by the shift ``z = z' + c₀``, ``c₀ = ε·center/(μ + ε)``: it makes every working
    set's solution unique, which the primal active set's descent argument needs. ε is taken
    relative to the lightest least-squares row's weight ``‖J_i‖²`` (never above ε itself): an
    absolute ε = 1e-12 weighed as much as a row of norm 1.2e-6, whose part of the answer each
    solve then damped by half, and the level stopped with that row violated by its whole
    target (fuzz ``scaled`` 5000109).
    """
    B, rhs, norms = _least_squares_rows(J, lo, up, kind, a, b, side, x, Z, final)
    if eps > 0.0 and norms.size:
        eps = eps * min(1.0, norms.min() ** 2)
    held = np.empty(ng, dtype=np.int64)
    p = 0
    for t in range(ng):
        if gs[t] != 0:
            held[p] = t
            p += 1
    E = np.empty((p, Z.shape[1]))
    e = np.empty(p)
    for q in range(p):
        t = held[q]
        i = gidx[t]
        E[q] = GZ[t] / gn[t]
        e[q] = ((glo[i] if gs[t] < 0 else gup[i]) - gx[t]) / gn[t]
    c0 = (eps / (mu + eps)) * center if eps > 0.0 else np.zeros(Z.shape[1])
    z, nu, gap, scale = _eq_lstsq(
        B, rhs - B @ c0, norms, E, e - E @ c0, mu + eps, tols[0], _norm(x), tols[3], tols[2]
    )
    z = z + c0
    nu_all = np.zeros(ng)
    for q in range(p):
        nu_all[held[q]] = nu[q]
    return z, nu_all, gap, scale


@njit(cache=True)
def _certified(
    J, lo, up, kind, a, b, y, nu, gap, scale, gidx, ng, glo, gup, gn, side, gs, tols, final
):  # pragma: no cover - compiled
    """KKT certificate of ``y`` (the working set's answer): the optimality proof of the level.

    Stationarity (``gap``), every inequality row in the piece the working set names (below
    ``l``, above ``u`` or inside, ``FEASIBILITY_TOL``), every free lock met, every held lock's
    multiplier of the right sign (``DUAL_TOL``).
    """
    rank_tol, feas_tol, dual_tol = tols[0], tols[1], tols[2]
    if gap > dual_tol:
        return False
    yn = _norm(y)
    # The round-off allowance of ``scale`` (rows of norm 1e6 met at their targets: their
    # residuals' rounding times their entries) can exceed the level's own resolved pull; the
    # gradient is then not known to the pull and nothing about the level is certified: a level
    # of rows of norm 1e-4 pulling 3.3e-9 under a tolerance of 2.3e-2 came out with ẏ 1.4e-7
    # off and the next level 1.2e-7 relative off (fuzz ``scaled`` 1235004309). A held lock's
    # multiplier of the wrong sign is judged against that pull too: a lock of a row of norm
    # 2e-2 stayed held with ν = −2.5e-4 against a pull of 2.7e-3 under a tolerance of 0.11,
    # and the level came out 6 % above its optimum (``scaled`` 1235003975).
    pull = np.inf if final else _resolved_pull(J, lo, up, kind, a, b, side, y, dual_tol)
    if dual_tol * scale >= pull:
        return False
    limit = min(scale, pull)
    if not final:
        for i in range(a, b):
            if kind[i] != 2:
                continue
            v = _row_dot(J, i, y)
            s = side[i - a]
            # where the row lies in its named piece, no tolerance (a row norm) is needed
            if s == 0 and (lo[i] <= v <= up[i]):
                continue
            if (s < 0 and v <= lo[i]) or (s > 0 and v >= up[i]):
                continue
            tl = _tol(feas_tol, J, i, yn)
            if s == 0 and (v < lo[i] - tl or v > up[i] + tl):
                return False
            if (s < 0 and v > lo[i] + tl) or (s > 0 and v < up[i] - tl):
                return False
    for t in range(ng):
        if gs[t] == 0:
            if gn[t] > rank_tol:
                i = gidx[t]
                v = _row_dot(J, i, y)
                if glo[i] <= v <= gup[i]:
                    continue
                tl = _tol(feas_tol, J, i, yn)
                if v < glo[i] - tl or v > gup[i] + tl:
                    return False
        elif nu[t] * gs[t] > dual_tol * limit:  # lower bound: ν ≥ 0; upper bound: ν ≤ 0
            return False
    return True


@njit(cache=True)
def _resolved_pull(J, lo, up, kind, a, b, side, y, dual_tol):  # pragma: no cover - compiled
    """The level's largest pull ``max_i ‖J_i‖ · |w_i|`` at ``y`` over its least-squares rows
    whose residual is resolved to ``dual_tol`` (``dual_tol · |w_i| > eps · |J_i|·|y|``: a
    residual of a few roundings is a met row's round-off, not a pull); ``inf`` if none, so
    that it bounds nothing."""
    eps = 2.220446049250313e-16
    pull = 0.0
    for i in range(a, b):
        if kind[i] == 3 or (kind[i] == 2 and side[i - a] == 0):
            continue
        v = _row_dot(J, i, y)
        target = up[i] if (kind[i] == 2 and side[i - a] > 0) else lo[i]
        w = v - target
        rho = 0.0
        for j in range(y.size):
            rho += abs(J[i, j]) * abs(y[j])
        if dual_tol * abs(w) > eps * rho:
            pull = max(pull, _row_norm(J, i) * abs(w))
    return pull if pull > 0.0 else np.inf


# numba does not see changes in the other kernel files: hqp/_jit_cache.py
_jit_cache.guard(_tol)
