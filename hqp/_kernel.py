"""The compiled cascade kernel (docs/performance.md): the whole lexicographic solve in one call.

It computes what :mod:`hqp.cascade` computes — the same levels, locks and tolerances — on the
rows of the whole hierarchy stacked into one matrix ``J`` (``ptr[k]:ptr[k+1]`` are level ``k``'s
rows), with three paths per level:

1. **Closed form**: Tikhonov/min-norm least squares of the level's equality rows in the locked
   nullspace ``x + Z z``; accepted when it meets the level's inequality rows and every locked
   inequality (``FEASIBILITY_TOL``), exactly as the reference.
2. **Active set with a KKT certificate**. The level objective ``½Σ dist²(J_i ẏ, [l_i, u_i])``
   is a convex, C¹, piecewise quadratic; a *guess* names, for each inequality row, the piece
   (``side`` −1: below ``l``, +1: above ``u``, 0: inside) and, for each locked inequality, whether
   it is held at a bound (``gside``). On a guess the level is an equality-constrained least
   squares, solved exactly; the guess is *certified* when the answer lies in the pieces it named,
   meets every inactive lock, has stationarity residual ≈ 0 and multipliers of the right sign —
   the KKT conditions of a convex problem, hence a proof of optimality. An uncertified guess is
   updated from the violations (primal–dual active-set step) up to ``max_iter`` times. The guess
   starts from the previous control step's (warm start) or from the closed form's violations.
3. **Fallback**: the kernel returns ``FALLBACK`` and the caller solves with the reference.

Row kinds (``kind``): 0 equality, 1 inequality with ``l = u`` (always a least-squares row),
2 inequality with a finite side, 3 inequality with no finite side (ignored).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._linalg import back_substitution, forward_substitution_transposed, min_norm_lstsq, pivoted_qr

OK = 0
FALLBACK = 1
#: A working-set step shorter than this (relative to ``1 + ‖z‖∞ + ‖w‖∞``) counts as none: the
#: point is stationary on its working set and the multipliers decide (round-off in the
#: equality-constrained solves is ~1e-13 on ill-conditioned levels).
STATIONARY_STEP = 1e-11
#: Proximal weight ε of the primal active set's working-set solves (see :func:`_eqp`); its bias
#: on a level optimum is ``O(ε‖Δz‖²)`` at most, and nil at the final, stationary point.
PROXIMAL_EPS = 1e-12
#: Per-level status codes written to ``status`` (0 unused).
CLOSED_FORM, ACTIVE_SET, LOCKED = 1, 2, 3


@njit(cache=True)
def _tol(tol, bound):  # pragma: no cover - compiled
    return tol * (1.0 + abs(bound))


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
def _restrict(J, rows, Z, rank_tol):  # pragma: no cover - compiled
    """``Z`` times an orthonormal basis of the nullspace of ``J[rows] Z``."""
    if rows.size == 0 or Z.shape[1] == 0:
        return Z
    Q, _, _, k = pivoted_qr(_rows_times(J, rows, Z).T.copy(), rank_tol)
    return Z @ np.ascontiguousarray(Q[:, k:])


@njit(cache=True)
def _locks_feasible(J, y, gidx, ng, glo, gup, tol):  # pragma: no cover - compiled
    for a in range(ng):
        i = gidx[a]
        v = _row_dot(J, i, y)
        if v < glo[i] - _tol(tol, glo[i]) or v > gup[i] + _tol(tol, gup[i]):
            return False
    return True


@njit(cache=True)
def _eq_lstsq(B, rhs, E, e, mu, rank_tol):  # pragma: no cover - compiled
    """``min ½‖B z − rhs‖² + ½μ‖z‖²`` s.t. ``E z = e`` (min-norm); returns ``(z, ν, gap, scale)``.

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
    u, _, _ = min_norm_lstsq(B @ N, rhs - B @ zp, mu, rank_tol)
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
    """Rows ``B = J_S Z`` and ``rhs = target − J_S x`` of the guess's least-squares pieces."""
    r = Z.shape[1]
    if final:  # min ‖ẏ‖² over x + Z z  ⇔  min ‖z + Zᵀx‖² (Z orthonormal)
        return np.eye(r), -(Z.T @ x)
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
    for t in range(nb):
        rhs[t] = target[t] - _row_dot(J, rows[t], x)
    return B, rhs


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
    set's solution unique, which the primal active set's descent argument needs.
    """
    B, rhs = _least_squares_rows(J, lo, up, kind, a, b, side, x, Z, final)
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
    z, nu, gap, scale = _eq_lstsq(B, rhs - B @ c0, E, e - E @ c0, mu + eps, rank_tol)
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
    if not final:
        for i in range(a, b):
            if kind[i] != 2:
                continue
            v = _row_dot(J, i, y)
            s = side[i - a]
            tl, tu = _tol(feas_tol, lo[i]), _tol(feas_tol, up[i])
            if s == 0 and (v < lo[i] - tl or v > up[i] + tu):
                return False
            if (s < 0 and v > lo[i] + tl) or (s > 0 and v < up[i] - tu):
                return False
    for t in range(ng):
        if gs[t] == 0:
            if gn[t] > rank_tol:
                v = _row_dot(J, gidx[t], y)
                i = gidx[t]
                if v < glo[i] - _tol(feas_tol, glo[i]) or v > gup[i] + _tol(feas_tol, gup[i]):
                    return False
        elif nu[t] * gs[t] > dual_tol * scale:  # lower bound: ν ≥ 0; upper bound: ν ≤ 0
            return False
    return True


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


@njit(cache=True)
def _lock(
    J, lo, up, kind, a, b, x, Z, closed_form, active_tol, rank_tol, gidx, ng, glo, gup
):  # pragma: no cover - compiled
    """Lock level rows ``a:b`` at ``x``: pinned rows into ``Z``, the others as inequalities.

    Pinned: ``l = u`` rows, equality rows (unless ``closed_form``: ``Z`` already excludes them)
    and, after an active-set solve, rows with ``|w| > active_tol``. Returns ``(Z, ng)``.
    """
    pinned = np.empty(b - a, dtype=np.int64)
    npin = 0
    for i in range(a, b):
        if kind[i] == 3 or (closed_form and kind[i] == 0):
            continue
        v = _row_dot(J, i, x)
        w = max(v - up[i], 0.0) + min(v - lo[i], 0.0)
        if kind[i] <= 1 or (not closed_form and abs(w) > active_tol):
            pinned[npin] = i
            npin += 1
        else:
            gidx[ng] = i
            glo[i] = min(lo[i], v)
            gup[i] = max(up[i], v)
            ng += 1
    return _restrict(J, pinned[:npin], Z, rank_tol), ng


@njit(cache=True)
def _warm_guess(
    lo, up, kind, a, b, gidx, ng, glo, gup, side_store, gside_row, side, gs
):  # pragma: no cover - compiled
    """The previous step's working set, cleaned of sides that have no finite bound now."""
    for i in range(a, b):
        s = side_store[i]
        if kind[i] != 2 or (s < 0 and not np.isfinite(lo[i])) or (s > 0 and not np.isfinite(up[i])):
            s = 0
        side[i - a] = s
    for t in range(ng):
        i = gidx[t]
        s = gside_row[i]
        if (s < 0 and not np.isfinite(glo[i])) or (s > 0 and not np.isfinite(gup[i])):
            s = 0
        gs[t] = s


@njit(cache=True)
def _solve_level(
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
    side_store,
    gside_row,
    warm,
    tols,
    max_iter,
    final,
    allow_primal,
):  # pragma: no cover - compiled
    """Active-set path of one level: the warm working set if it is certified at once, else (if
    ``allow_primal``) the primal active set from ``z = 0``, whose answer is certified too.
    Returns ``(ok, y)``."""
    rank_tol = tols[0]
    GZ = _rows_times(J, gidx[:ng], Z)
    gn = np.zeros(ng)
    gx = np.zeros(ng)
    for t in range(ng):
        gn[t] = np.sqrt(np.sum(GZ[t] ** 2))
        gx[t] = _row_dot(J, gidx[t], x)
    side = np.zeros(b - a, dtype=np.int8)
    gs = np.zeros(ng, dtype=np.int8)
    ok = False
    y = x
    if warm:
        _warm_guess(lo, up, kind, a, b, gidx, ng, glo, gup, side_store, gside_row, side, gs)
        for t in range(ng):
            if gn[t] <= rank_tol:
                gs[t] = 0
        z, nu, gap, scale = _eqp(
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
            0.0,
            np.zeros(Z.shape[1]),
        )
        y = x + Z @ z
        ok = _certified(
            J, lo, up, kind, a, b, y, nu, gap, scale, gidx, ng, glo, gup, gn, side, gs, tols, final
        )
    if not ok and allow_primal:
        done, z = _primal_active_set(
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
            tols,
            max_iter,
            final,
        )
        if done:
            z, nu, gap, scale = _eqp(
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
            y = x + Z @ z
            ok = _certified(
                J,
                lo,
                up,
                kind,
                a,
                b,
                y,
                nu,
                gap,
                scale,
                gidx,
                ng,
                glo,
                gup,
                gn,
                side,
                gs,
                tols,
                final,
            )
    if ok:
        for i in range(a, b):
            side_store[i] = side[i - a]
        gside_row[:] = 0
        for t in range(ng):
            gside_row[gidx[t]] = gs[t]
    return ok, y


@njit(cache=True)
def row_kinds(lo, up, eq):  # pragma: no cover - compiled
    """Row kinds of the module docstring from the bounds and the equality flags."""
    kind = np.empty(lo.size, dtype=np.int8)
    for i in range(lo.size):
        if eq[i]:
            kind[i] = 0
        elif lo[i] == up[i]:
            kind[i] = 1
        elif np.isfinite(lo[i]) or np.isfinite(up[i]):
            kind[i] = 2
        else:
            kind[i] = 3
    return kind


@njit(cache=True)
def solve(
    J, lo, up, eq, ptr, mu, tols, active_tol, max_iter, side, gside, warm, x, w, status
):  # pragma: no cover - compiled
    """The cascade on the stacked rows; writes ``x``, the slacks ``w`` and ``status``; returns OK
    or FALLBACK. With ``warm``, ``status`` holds the previous solve's statuses on entry: a level
    that needed the active set then tries its kept working set before the closed form.

    ``eq[i]`` is 1 for an equality row (:func:`row_kinds` derives the kinds).
    ``tols = (rank_tol, feasibility_tol, dual_tol)``; ``side`` (rows) and ``gside``
    (levels + 1 × rows) hold the active-set guesses, read when ``warm`` and always rewritten.
    """
    rank_tol, feas_tol = tols[0], tols[1]
    M, n = J.shape
    L = ptr.size - 1
    kind = row_kinds(lo, up, eq)
    x[:] = 0.0
    Z = np.eye(n)
    gidx = np.empty(M, dtype=np.int64)
    glo = np.zeros(M)
    gup = np.zeros(M)
    ng = 0
    for k in range(L):
        a, b = ptr[k], ptr[k + 1]
        if Z.shape[1] == 0:
            status[k] = LOCKED
            continue
        eq = np.empty(b - a, dtype=np.int64)
        m_eq = 0
        for i in range(a, b):
            if kind[i] == 0:
                eq[m_eq] = i
                m_eq += 1
        mu_k = mu if m_eq > 0 else 0.0
        if warm and status[k] == ACTIVE_SET:  # last step needed the active set: try it first
            ok, y = _solve_level(
                J,
                lo,
                up,
                kind,
                a,
                b,
                x,
                Z,
                mu_k,
                gidx,
                ng,
                glo,
                gup,
                side,
                gside[k],
                True,
                tols,
                max_iter,
                False,
                False,
            )
            if ok:
                x[:] = y
                Z, ng = _lock(
                    J, lo, up, kind, a, b, x, Z, False, active_tol, rank_tol, gidx, ng, glo, gup
                )
                continue
        cand = x.copy()
        Zc = Z
        if m_eq > 0:
            rows = eq[:m_eq]
            rhs = np.empty(m_eq)
            for t in range(m_eq):
                rhs[t] = lo[rows[t]] - _row_dot(J, rows[t], x)
            u, Q, kq = min_norm_lstsq(_rows_times(J, rows, Z), rhs, mu_k, rank_tol)
            cand = x + Z @ u
            Zc = Z @ np.ascontiguousarray(Q[:, kq:])
        feasible = _locks_feasible(J, cand, gidx, ng, glo, gup, feas_tol)
        for i in range(a, b):
            if feasible and (kind[i] == 1 or kind[i] == 2):
                v = _row_dot(J, i, cand)
                if v < lo[i] - _tol(feas_tol, lo[i]) or v > up[i] + _tol(feas_tol, up[i]):
                    feasible = False
        if feasible:
            x[:] = cand
            for i in range(a, b):
                side[i] = 0
            gside[k, :] = 0
            Z, ng = _lock(
                J, lo, up, kind, a, b, x, Zc, True, active_tol, rank_tol, gidx, ng, glo, gup
            )
            status[k] = CLOSED_FORM
            continue
        ok, y = _solve_level(
            J,
            lo,
            up,
            kind,
            a,
            b,
            x,
            Z,
            mu_k,
            gidx,
            ng,
            glo,
            gup,
            side,
            gside[k],
            warm,
            tols,
            max_iter,
            False,
            True,
        )
        if not ok:
            return FALLBACK
        x[:] = y
        Z, ng = _lock(J, lo, up, kind, a, b, x, Z, False, active_tol, rank_tol, gidx, ng, glo, gup)
        status[k] = ACTIVE_SET
    if Z.shape[1] > 0:
        cand = x - Z @ (Z.T @ x)
        if _locks_feasible(J, cand, gidx, ng, glo, gup, feas_tol):
            x[:] = cand
        else:
            ok, y = _solve_level(
                J,
                lo,
                up,
                kind,
                0,
                0,
                x,
                Z,
                0.0,
                gidx,
                ng,
                glo,
                gup,
                side,
                gside[L],
                warm,
                tols,
                max_iter,
                True,
                True,
            )
            if not ok:
                return FALLBACK
            x[:] = y
    for i in range(n):
        if not np.isfinite(x[i]):
            return FALLBACK
    for i in range(M):
        v = _row_dot(J, i, x)
        w[i] = max(v - up[i], 0.0) + min(v - lo[i], 0.0)
    return OK
