"""The active-set pieces of the compiled cascade kernel (docs/performance.md, hqp/_kernel.py).

A level's working set ``(side, gs)`` names, for each inequality row, the piece of
``dist²(J_i ẏ, [l_i, u_i])`` it is on (−1 below ``l``, +1 above ``u``, 0 inside) and, for each
locked inequality, whether it is held at a bound. On a working set the level is an
equality-constrained least squares (:func:`_eqp`); :func:`_certified` is its KKT test and
:func:`_primal_active_set` the classical primal active-set method that finds a working set
when the previous step's is not certified.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _jit_cache
from ._linalg import (
    back_substitution,
    dropped_directions,
    forward_substitution_transposed,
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
    """``‖y‖`` (the scale of the round-off of ``J_i y``: docs/numerics.md §1)."""
    return np.sqrt(np.sum(y**2))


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
    """``J[rows] @ Z``."""
    out = np.zeros((rows.size, Z.shape[1]))
    for a in range(rows.size):
        i = rows[a]
        for c in range(Z.shape[1]):
            s = 0.0
            for t in range(J.shape[1]):
                s += J[i, t] * Z[t, c]
            out[a, c] = s
    return out


@njit(cache=True)
def _restrict(J, rows, Z, rank_tol, roundoff_tol):  # pragma: no cover - compiled
    """``(Z N, dropped)``: ``N`` an orthonormal basis of the nullspace of ``J[rows] Z`` (rank
    decided on unit rows: scale never enters a rank decision) and the number of directions
    dropped below ``rank_tol`` (:func:`hqp._linalg.dropped_directions`)."""
    if rows.size == 0 or Z.shape[1] == 0:
        return Z, 0
    JZ = _rows_times(J, rows, Z)
    for a in range(rows.size):
        nrm = np.sqrt(np.sum(J[rows[a]] ** 2))
        if nrm > 0.0:
            JZ[a] /= nrm
    Q, _, _, k = pivoted_qr(JZ.T.copy(), rank_tol)
    dropped = 0
    if k < min(rows.size, Z.shape[1]):
        dropped = dropped_directions(JZ, rank_tol, roundoff_tol)
    return Z @ np.ascontiguousarray(Q[:, k:]), dropped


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
def _eq_lstsq(B, rhs, norms, E, e, mu, rank_tol):  # pragma: no cover - compiled
    """``min ½‖B z − rhs‖² + ½μ‖z‖²`` s.t. ``E z = e`` (min-norm); returns ``(z, ν, gap, scale)``.

    ``norms``: the norms of the rows ``B`` was projected from; the rank of ``B`` is decided on
    ``B / norms`` (a row of norm 1e-6 next to rows of norm 1e3 is not "dependent").

    ``E = Q R Πᵀ``-factorized through ``Eᵀ``: ``z = z_p + N u`` with ``z_p`` the min-norm
    particular solution and ``N`` the nullspace basis; ``ν`` solves ``Eᵀ ν = ∇`` on the pivot
    rows (zero on dependent ones); ``gap`` is the largest of the stationarity residual
    ``‖∇ − Eᵀν‖∞`` and the inconsistency ``‖E z − e‖∞``, ``scale`` the size it is judged by.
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
    scale = 1.0
    for j in range(r):
        s = mu * abs(z[j])
        for i in range(B.shape[0]):
            s += abs(B[i, j] * res[i])
        scale = max(scale, s)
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
    J,
    lo,
    up,
    kind,
    a,
    b,
    x,
    Z,
    mu,
    gidx,
    ng,
    glo,
    gup,
    GZ,
    gn,
    gx,
    side,
    gs,
    rank_tol,
    final,
    eps,
    center,
):  # pragma: no cover - compiled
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
    z, nu, gap, scale = _eq_lstsq(B, rhs - B @ c0, norms, E, e - E @ c0, mu + eps, rank_tol)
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
        elif nu[t] * gs[t] > dual_tol * scale:  # lower bound: ν ≥ 0; upper bound: ν ≤ 0
            return False
    return True


@njit(cache=True)
def _objective(J, lo, up, kind, a, b, side, x, Z, mu, final, z):  # pragma: no cover - compiled
    """``(‖B z − rhs‖² + μ‖z‖², (‖B‖‖z‖ + ‖rhs‖)²)`` on the least-squares rows of the working
    set ``side``: the objective and the size of its round-off."""
    B, rhs, _ = _least_squares_rows(J, lo, up, kind, a, b, side, x, Z, final)
    res = B @ z - rhs
    size = (np.sqrt(np.sum(B**2)) * _norm(z) + _norm(rhs)) ** 2
    return np.sum(res**2) + mu * np.sum(z**2), size


@njit(cache=True)
def _released_row(
    J, lo, up, kind, a, b, x, Z, mu, gidx, ng, glo, gup, GZ, gn, gx, side, gs, nu, scale, tols,
    final, z, y,
):  # pragma: no cover - compiled  # fmt: skip
    """A held row to release by the objective (docs/numerics.md §2 step 7): ``q`` for level row
    ``a + q``, ``b − a + t`` for held lock ``t``, or −1.

    The multiplier test is normwise: a row on an outside piece whose residual has the wrong
    sign by less than its tolerance hides a better point when a row weighted 1e-12 of the others
    pays for holding it (fuzz ``scaled`` 5000109: a row of norm 1.2e-6 left violated by its
    whole target, level ‖w‖² 4e-11 instead of 2e-26, and the next level 1e21 off). Each held row
    whose residual has the wrong sign beyond the round-off of its value (``n · eps · ‖J_i‖ ·
    ‖ẏ‖``, the resolution of ``ẏ``) is tried: it is released when the working-set
    minimiser without it puts the row inside its bounds and lowers the objective by more than
    round-off (``lstsq_rcond`` relative, as :func:`hqp.active_set.no_gain`). Held locks the
    same, by the sign of their multiplier ν beyond ``roundoff_tol`` times the gradient's scale
    (a lock held by the pull of a row of norm 1e-5, fuzz ``scaled`` 5000039: ν = 2e-12).
    Candidates within round-off are not tried: on UVMS-like stacks every one seen was (rows
    1e-16 relative, multipliers ≤ 6e-15), and trying them cost a sixth more solves.
    """
    if final:
        return -1
    rcond = tols[5]
    base, size = -1.0, 0.0
    resolution = J.shape[1] * np.finfo(np.float64).eps * _norm(y)  # of ẏ, as hqp/refine.py
    for q in range(b - a):
        s = side[q]
        if s == 0:
            continue
        i = a + q
        bound = up[i] if s > 0 else lo[i]
        if (_row_dot(J, i, y) - bound) * s >= -resolution * _row_norm(J, i):
            continue
        if base < 0.0:
            base, size = _objective(J, lo, up, kind, a, b, side, x, Z, mu, final, z)
        side[q] = 0
        zt, _, _, _ = _eqp(
            J, lo, up, kind, a, b, x, Z, mu, gidx, ng, glo, gup, GZ, gn, gx, side, gs,
            tols[0], final, 0.0, z,
        )  # fmt: skip
        side[q] = s
        v = _row_dot(J, i, x + Z @ zt)
        side[q] = 0  # inside its bounds the released row's term is 0
        new, _ = _objective(J, lo, up, kind, a, b, side, x, Z, mu, final, zt)
        side[q] = s
        if lo[i] <= v <= up[i] and base - new > rcond * base + rcond**2 * size:
            return q
    for t in range(ng):  # lower bound: ν ≥ 0; upper bound: ν ≤ 0; round-off: roundoff_tol
        if gs[t] == 0 or nu[t] * gs[t] <= tols[3] * scale:
            continue
        if base < 0.0:
            base, size = _objective(J, lo, up, kind, a, b, side, x, Z, mu, final, z)
        s = gs[t]
        gs[t] = 0
        zt, _, _, _ = _eqp(
            J, lo, up, kind, a, b, x, Z, mu, gidx, ng, glo, gup, GZ, gn, gx, side, gs,
            tols[0], final, 0.0, z,
        )  # fmt: skip
        gs[t] = s
        i = gidx[t]
        v = _row_dot(J, i, x + Z @ zt)
        new, _ = _objective(J, lo, up, kind, a, b, side, x, Z, mu, final, zt)
        if glo[i] <= v <= gup[i] and base - new > rcond * base + rcond**2 * size:
            return b - a + t
    return -1


@njit(cache=True)
def _step_to_block(s0, ds, lo, up, alpha):  # pragma: no cover - compiled
    """Largest step ``≤ alpha`` keeping ``s0 + α ds`` in ``[lo, up]``, and the side blocked."""
    if ds < -1e-300 and lo > -np.inf:
        t = max((lo - s0) / ds, 0.0)
        if t < alpha:
            return t, -1
    if ds > 1e-300 and up < np.inf:
        t = max((up - s0) / ds, 0.0)
        if t < alpha:
            return t, 1
    return alpha, 0


@njit(cache=True)
def _primal_active_set(
    J, lo, up, kind, a, b, x, Z, mu, gidx, ng, glo, gup, GZ, gn, gx, side, gs, tols, max_iter, final
):  # pragma: no cover - compiled
    """Classical primal active set on ``(z, w)`` from the feasible start ``z = 0``.

    Variables: the step ``z`` and the slacks ``w`` of the inequality rows; constraints
    ``l ≤ C(x + Zz) − w ≤ u`` and the locks. A row held at a bound contributes
    ``(C y − bound)²`` to the least squares (its ``w``); a free row has ``w = 0``. Each iteration
    solves the working set's least squares, steps to it or to the first blocking constraint (which
    joins the working set), and at a stationary point drops the constraint whose multiplier has
    the wrong sign; none left means optimal. Returns ``(ok, z)``.
    """
    rank_tol, feas_tol, dual_tol = tols[0], tols[1], tols[2]
    r = Z.shape[1]
    m = b - a
    CZ = np.zeros((m, r))
    Cx = np.zeros(m)
    z = np.zeros(r)
    w = np.zeros(m)
    for i in range(a, b):
        side[i - a] = 0
        if kind[i] != 2:
            continue
        for c in range(r):
            s = 0.0
            for t in range(J.shape[1]):
                s += J[i, t] * Z[t, c]
            CZ[i - a, c] = s
        v = _row_dot(J, i, x)
        Cx[i - a] = v
        if v < lo[i]:
            side[i - a], w[i - a] = -1, v - lo[i]
        elif v > up[i]:
            side[i - a], w[i - a] = 1, v - up[i]
    gs[:] = 0
    for _ in range(max_iter):
        zs, nu, gap, scale = _eqp(
            J,
            lo,
            up,
            kind,
            a,
            b,
            x,
            Z,
            mu,
            gidx,
            ng,
            glo,
            gup,
            GZ,
            gn,
            gx,
            side,
            gs,
            rank_tol,
            final,
            PROXIMAL_EPS,
            z,
        )
        if gap > dual_tol:
            return False, z
        ws = np.zeros(m)
        for q in range(m):
            if side[q] != 0:
                ws[q] = Cx[q] + CZ[q] @ zs - (up[a + q] if side[q] > 0 else lo[a + q])
        dz = zs - z
        dw = ws - w
        size = 1.0 + np.abs(z).max() if r else 1.0
        if m:
            size += np.abs(w).max()
        moved = (np.abs(dz).max() if r else 0.0) + (np.abs(dw).max() if m else 0.0)
        if moved <= STATIONARY_STEP * size:
            worst, drop_row, drop_lock = 0.0, -1, -1
            for q in range(m):  # held row: multiplier λ = −w (lower) or w (upper), λ ≥ 0
                if side[q] != 0:
                    bound = lo[a + q] if side[q] < 0 else up[a + q]
                    bad = -ws[q] * side[q] / (1.0 + abs(bound))
                    if bad > feas_tol and bad > worst:
                        worst, drop_row, drop_lock = bad, q, -1
            for t in range(ng):
                if gs[t] != 0 and nu[t] * gs[t] > dual_tol * scale:
                    bad = nu[t] * gs[t] / scale
                    if bad > worst:
                        worst, drop_row, drop_lock = bad, -1, t
            z, w = zs, ws
            if drop_row < 0 and drop_lock < 0:
                q = _released_row(
                    J, lo, up, kind, a, b, x, Z, mu, gidx, ng, glo, gup, GZ, gn, gx, side, gs,
                    nu, scale, tols, final, z, x + Z @ z,
                )  # fmt: skip
                if q >= m:
                    drop_lock = q - m
                else:
                    drop_row = q
            if drop_row < 0 and drop_lock < 0:
                return True, z
            if drop_row >= 0:
                side[drop_row] = 0
            else:
                gs[drop_lock] = 0
            continue
        alpha, block_row, block_lock, block_side = 1.0, -1, -1, 0
        for q in range(m):
            if kind[a + q] != 2 or side[q] != 0:
                continue
            s0 = Cx[q] + CZ[q] @ z - w[q]
            ds = CZ[q] @ dz - dw[q]
            t_, sd = _step_to_block(s0, ds, lo[a + q], up[a + q], alpha)
            if sd != 0:
                alpha, block_row, block_lock, block_side = t_, q, -1, sd
        for t in range(ng):
            if gs[t] != 0 or gn[t] <= rank_tol:
                continue
            i = gidx[t]
            t_, sd = _step_to_block(gx[t] + GZ[t] @ z, GZ[t] @ dz, glo[i], gup[i], alpha)
            if sd != 0:
                alpha, block_row, block_lock, block_side = t_, -1, t, sd
        if block_side == 0:
            z, w = zs, ws
        else:
            z = z + alpha * dz
            w = w + alpha * dw
            if block_row >= 0:
                side[block_row] = block_side
            else:
                gs[block_lock] = block_side
    return False, z


# numba does not see changes in the other kernel files: hqp/_jit_cache.py
_jit_cache.guard(_tol)
