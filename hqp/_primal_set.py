"""The primal active set of the compiled kernel and its release test (hqp/_kernel.py,
docs/numerics.md §2 step 7 and "The compiled kernel").

:func:`_primal_active_set` is the classical primal active-set method that finds a level's
working set when the previous step's is not certified; :func:`_released_row` is the test by
the objective that its (normwise) multiplier test and the warm certificate are backed by.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _jit_cache
from ._active_set import (
    PROXIMAL_EPS,
    STATIONARY_STEP,
    _eqp,
    _least_squares_rows,
    _norm,
    _row_dot,
    _row_norm,
)


@njit(cache=True)
def _objective(J, lo, up, kind, a, b, side, x, Z, mu, final, z):  # pragma: no cover - compiled
    """``(‖B z − rhs‖² + μ‖z‖², (‖B‖‖z‖ + ‖rhs‖)²)`` on the least-squares rows of the working
    set ``side``: the objective and the size of its round-off."""
    B, rhs, _ = _least_squares_rows(J, lo, up, kind, a, b, side, x, Z, final)
    res = B @ z - rhs
    size = (np.sqrt(np.sum(B**2)) * _norm(z) + _norm(rhs)) ** 2
    return np.sum(res**2) + mu * np.sum(z**2), size


@njit(cache=True)
def _without(
    J, lo, up, kind, a, b, x, Z, mu, gidx, ng, glo, gup, GZ, gn, gx, side, gs, tols, final, z
):  # pragma: no cover - compiled
    """``(ẏ, objective)`` of the working set ``(side, gs)`` as the caller left it (one row
    released): its equality-constrained minimiser (min-norm, no proximal term)."""
    zt, _, _, _ = _eqp(
        J, lo, up, kind, a, b, x, Z, mu, gidx, ng, glo, gup, GZ, gn, gx, side, gs, tols,
        final, 0.0, z,
    )  # fmt: skip
    return x + Z @ zt, _objective(J, lo, up, kind, a, b, side, x, Z, mu, final, zt)[0]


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
        side[q] = 0  # inside its bounds the released row's term is 0
        yt, new = _without(J, lo, up, kind, a, b, x, Z, mu, gidx, ng, glo, gup, GZ, gn, gx,
                           side, gs, tols, final, z)  # fmt: skip
        side[q] = s
        v = _row_dot(J, i, yt)
        if lo[i] <= v <= up[i] and base - new > rcond * base + rcond**2 * size:
            return q
    for t in range(ng):  # lower bound: ν ≥ 0; upper bound: ν ≤ 0; round-off: roundoff_tol
        if gs[t] == 0 or nu[t] * gs[t] <= tols[3] * scale:
            continue
        if base < 0.0:
            base, size = _objective(J, lo, up, kind, a, b, side, x, Z, mu, final, z)
        s = gs[t]
        gs[t] = 0
        yt, new = _without(J, lo, up, kind, a, b, x, Z, mu, gidx, ng, glo, gup, GZ, gn, gx,
                           side, gs, tols, final, z)  # fmt: skip
        gs[t] = s
        i = gidx[t]
        v = _row_dot(J, i, yt)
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
            tols,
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
_jit_cache.guard(_objective)
