"""The compiled cascade kernel (docs/performance.md): the whole lexicographic solve in one call.

It computes what :mod:`hqp.cascade` computes — the same levels, locks and tolerances — on the
rows of the whole hierarchy stacked into one matrix ``J`` (``ptr[k]:ptr[k+1]`` are level ``k``'s
rows), with three paths per level:

1. **Closed form**: Tikhonov/min-norm least squares of the level's equality and ``l = u`` rows
   in the locked nullspace ``x + Z z``; accepted when it meets the level's inequality rows and
   every locked inequality (``FEASIBILITY_TOL``), exactly as the reference.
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

from . import _jit_cache
from ._active_set import (
    PROXIMAL_EPS,
    _certified,
    _eqp,
    _locks_feasible,
    _norm,
    _restrict,
    _row_dot,
    _row_norm,
    _rows_times,
    _tol,
)
from ._clock import cycles
from ._closed_form import closed_form_step, memo_sizes
from ._handover import unreadable_sign, working_set_ratio
from ._linalg import row_rounding
from ._primal_set import _primal_active_set, _released_row
from ._warm_set import _warm_guess, closest_point, unique_optimum

OK = 0
#: A level's active set was not certified: ``status`` of that level is set to 0 (every level
#: before it has its status; all of them set means the final minimum-norm stage).
FALLBACK = 1
#: The answer is not finite (overflow).
NOT_FINITE = 2
#: Per-level status codes written to ``status`` (0 unused).
CLOSED_FORM, ACTIVE_SET, LOCKED = 1, 2, 3


@njit(cache=True)
def _lock(
    J, lo, up, kind, a, b, x, Z, closed_form, active_tol, tols, gidx, ng, glo, gup
):  # pragma: no cover - compiled
    """Lock level rows ``a:b`` at ``x``: pinned rows into ``Z``, the others as inequalities.

    Pinned: equality and ``l = u`` rows (unless ``closed_form``: ``Z`` already excludes them),
    after an active-set solve rows with ``|w| > active_tol · ‖J_i‖ · ‖ẏ‖``: ``(Z, ng, dropped,
    ratio)``, ``ratio`` the pinned rows' :func:`hqp._linalg.kept_pivot_ratio`"""
    pinned = np.empty(b - a, dtype=np.int64)
    npin = 0
    xn = _norm(x)
    for i in range(a, b):
        if kind[i] == 3 or (closed_form and kind[i] <= 1):
            continue
        v = _row_dot(J, i, x)
        w = max(v - up[i], 0.0) + min(v - lo[i], 0.0)
        if kind[i] <= 1 or (not closed_form and w != 0.0 and abs(w) > _tol(active_tol, J, i, xn)):
            pinned[npin] = i
            npin += 1
        else:
            gidx[ng] = i
            glo[i] = min(lo[i], v)
            gup[i] = max(up[i], v)
            ng += 1
    Z, dropped, ratio = _restrict(J, pinned[:npin], Z, tols[0], tols[3])
    return Z, ng, dropped, ratio


@njit(cache=True)
def _solve_level(
    J, lo, up, kind, a, b, x, Z, mu, gidx, ng, glo, gup, side_store, gside_row, warm, tols,
    max_iter, final, allow_primal, damped,
):  # pragma: no cover - compiled  # fmt: skip
    """Active-set path of one level: the warm working set if it is certified at once, else (if
    ``allow_primal``) the primal active set from ``z = 0``, whose answer is certified too.
    ``damped``: the solver damps its equality levels (where the level stops then matters).
    Returns ``(ok, y, ratio)``, ``ratio`` the working set's
    :func:`hqp._handover.working_set_ratio`."""
    rank_tol = tols[0]
    GZ = _rows_times(J, gidx[:ng], Z)
    gn = np.zeros(ng)
    gx = np.zeros(ng)
    for t in range(ng):
        gn[t] = _row_norm(GZ, t)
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
        z, nu, gap, scale = _eqp(J, lo, up, kind, a, b, x, Z, mu, gidx, ng, glo, gup, GZ, gn, gx,
                                 side, gs, tols, final, 0.0, np.zeros(Z.shape[1]))  # fmt: skip
        y = x + Z @ z
        ok = _certified(
            J, lo, up, kind, a, b, y, nu, gap, scale, gidx, ng, glo, gup, gn, side, gs, tols, final
        )
        ok = ok and _released_row(J, lo, up, kind, a, b, x, Z, mu, gidx, ng, glo, gup, GZ, gn,
                                  gx, side, gs, nu, scale, tols, final, z, y) < 0  # fmt: skip
        if ok and damped and mu == 0.0 and not final:  # a face of optima (hqp/_warm_set.py)
            ok = unique_optimum(J, kind, a, b, side, Z, rank_tol) or closest_point(
                J, lo, up, kind, a, b, side, y, z, Z, GZ, gidx[:ng], gs, tols
            )
    if not ok and allow_primal:
        done, z = _primal_active_set(J, lo, up, kind, a, b, x, Z, mu, gidx, ng, glo, gup, GZ, gn,
                                     gx, side, gs, tols, max_iter, final)  # fmt: skip
        if done:
            z, nu, gap, scale = _eqp(J, lo, up, kind, a, b, x, Z, mu, gidx, ng, glo, gup, GZ, gn,
                                     gx, side, gs, tols, final, PROXIMAL_EPS, z)  # fmt: skip
            y = x + Z @ z
            ok = _certified(J, lo, up, kind, a, b, y, nu, gap, scale, gidx, ng, glo, gup, gn, side,
                            gs, tols, final)  # fmt: skip
    ratio = 1.0
    if ok:
        for i in range(a, b):
            side_store[i] = side[i - a]
        gside_row[:] = 0
        for t in range(ng):
            gside_row[gidx[t]] = gs[t]
        ratio = working_set_ratio(J, kind, a, b, side, gidx, ng, gs, Z, rank_tol)
    return ok, y, ratio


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
    J, lo, up, eq, ptr, mu, tols, active_tol, max_iter, side, gside, warm, x, w, status, dropped,
    mf, mi, use_memo, ticks,
):  # pragma: no cover - compiled  # fmt: skip
    """The cascade on the stacked rows; writes ``x``, the slacks ``w``, ``status`` and ``ticks``
    (per level, then the minimum-norm stage: :func:`hqp._clock.cycles` counts spent); returns
    ``(code, any level dropped a direction, smallest kept pivot ratio)``, code OK, FALLBACK or
    NOT_FINITE; the ratio (:func:`hqp._linalg.kept_pivot_ratio`, 1 for none) estimates ``1/κ``
    of the worst-conditioned factorization the answer went through. With ``warm``,
    ``status`` holds the previous solve's statuses on entry: a level that needed the active set
    then tries its kept working set before the closed form. ``mf``/``mi`` are the closed-form
    memo (:mod:`hqp._closed_form`), consulted when ``use_memo`` (always refreshed).

    ``eq[i]`` is 1 for an equality row (:func:`row_kinds` derives the kinds).
    ``tols = (rank_tol, feasibility_tol, dual_tol, roundoff_tol, active_tol, lstsq_rcond)``;
    ``dropped`` (levels) receives the directions each level dropped below ``rank_tol``; ``side``
    (rows) and ``gside`` (levels + 1 × rows) hold the active-set guesses, read when ``warm``
    and always rewritten.
    """
    feas_tol = tols[1]
    M, n = J.shape
    L = ptr.size - 1
    kind = row_kinds(lo, up, eq)
    x[:] = 0.0
    dropped[:] = 0
    Z = np.eye(n)
    gidx = np.empty(M, dtype=np.int64)
    glo = np.zeros(M)
    gup = np.zeros(M)
    ng = 0
    worst = 1.0  # the smallest kept_pivot_ratio of the levels' factorizations
    for k in range(L):
        t0 = cycles()
        a, b = ptr[k], ptr[k + 1]
        if Z.shape[1] == 0:
            status[k] = LOCKED
            ticks[k] = cycles() - t0
            continue
        eq = np.empty(b - a, dtype=np.int64)
        m_eq = 0
        for i in range(a, b):
            if kind[i] <= 1:  # equality rows and l = u rows: the same least-squares rows
                eq[m_eq] = i
                m_eq += 1
        mu_k = mu if m_eq > 0 else 0.0
        # The closed form comes first even when the last step needed the active set: a level
        # whose optimum is not unique (e.g. inequalities all met) must end at the point the cold
        # solve reaches, or the damped levels below it (μ‖Δẏ‖² from that point) would differ.
        cand = x.copy()
        Zc = Z
        closed_dropped = 0
        closed_ratio = 1.0
        if m_eq > 0:  # its factors kept across solves (hqp/_closed_form.py)
            cand, Zc, closed_dropped, closed_ratio = closed_form_step(
                J, lo, eq[:m_eq], x, Z, mu_k, tols, k, mf, mi, use_memo
            )
        feasible = _locks_feasible(J, cand, gidx, ng, glo, gup, feas_tol)
        cn = _norm(cand)
        for i in range(a, b):
            if feasible and kind[i] == 2:
                v = _row_dot(J, i, cand)
                if (v < lo[i] and v < lo[i] - _tol(feas_tol, J, i, cn)) or (
                    v > up[i] and v > up[i] + _tol(feas_tol, J, i, cn)
                ):
                    feasible = False
        if feasible:
            x[:] = cand
            for i in range(a, b):
                side[i] = 0
            gside[k, :] = 0
            Z, ng, more, ratio = _lock(
                J, lo, up, kind, a, b, x, Zc, True, active_tol, tols, gidx, ng, glo, gup
            )
            dropped[k] = closed_dropped + more
            worst = min(worst, closed_ratio, ratio)
            status[k] = CLOSED_FORM
            ticks[k] = cycles() - t0
            continue
        ok, y, solved = _solve_level(J, lo, up, kind, a, b, x, Z, mu_k, gidx, ng, glo, gup,
                                     side, gside[k], warm, tols, max_iter, False, True,
                                     mu > 0.0)  # fmt: skip
        if not ok:
            status[k] = 0  # the level the caller reports as needing the fallback
            return FALLBACK, False, worst
        x[:] = y
        Z, ng, dropped[k], ratio = _lock(
            J, lo, up, kind, a, b, x, Z, False, active_tol, tols, gidx, ng, glo, gup
        )
        worst = min(worst, ratio, solved)
        status[k] = ACTIVE_SET
        ticks[k] = cycles() - t0
    t0 = cycles()
    if Z.shape[1] > 0:
        cand = x - Z @ (Z.T @ x)
        if _locks_feasible(J, cand, gidx, ng, glo, gup, feas_tol):
            x[:] = cand
        else:
            ok, y, solved = _solve_level(J, lo, up, kind, 0, 0, x, Z, 0.0, gidx, ng, glo, gup,
                                         side, gside[L], warm, tols, max_iter, True, True,
                                         mu > 0.0)  # fmt: skip
            if not ok:
                return FALLBACK, False, worst
            x[:] = y
            worst = min(worst, solved)
    ticks[L] = cycles() - t0
    for i in range(n):
        if not np.isfinite(x[i]):
            return NOT_FINITE, False, worst
    for i in range(M):
        v = _row_dot(J, i, x)
        w[i] = max(v - up[i], 0.0) + min(v - lo[i], 0.0)
    return OK, dropped.any(), worst


#: ``solve_packed``'s int buffer starts with ``(M, n, L, max_iter)``; codes and flags.
HEAD = 4
#: ``solve_packed``: the row data is not of the structure's size (the caller validates).
BAD_ROWS = 3
#: ``solve_packed``: the answer is at the resolution of ``ẏ`` — its *resolution*, the rounding
#: of ``x`` (:func:`hqp._linalg.row_rounding`, ``max_i eps · |J_i|·|ẏ|``) amplified by the
#: conditioning of the factorizations it went through (``1 / kept_pivot_ratio``), exceeds the
#: hand-over threshold (``hqp.numerics.ROUNDING_HANDOVER``, docs/numerics.md §5a): the caller
#: hands the hierarchy to the numpy cascade, which refines.
ROUNDING = 4
#: ``solve_packed``: an inequality row held in a least-squares piece has a slack within
#: ``fb[t + 9]`` (``hqp.numerics.SIGN_ROUNDINGS``) of its own rounding, on a level with a
#: residual beyond rounding elsewhere (:func:`hqp._handover.unreadable_sign`): its
#: multiplier's sign cannot be read, the caller hands the hierarchy to the numpy cascade.
#: ``out[n + M + L + 1]`` then holds the row's index.
UNREADABLE_SIGN = 5
#: ``solve_packed`` flags: the warm start, the kept closed-form factors.
WARM, USE_MEMO = 1, 2


@njit(cache=True)
def layout(M, n, L):  # pragma: no cover - compiled
    """Offsets in the buffers of :func:`solve_packed` for ``M`` rows, ``n`` variables, ``L``
    levels: ``(float memo start, float size, int memo start, int size, int8 size, out size)``.

    * float64: ``J`` (M × n, C order), lower (M), upper (M), ``tols`` (6), μ, active_tol, the
      rounding hand-over threshold, the sign's roundings, the closed-form memo ``mf``;
    * int64: ``(M, n, L, max_iter)``, ``ptr`` (L + 1), ``dropped`` (L), the memo ``mi``;
    * int8: equality flags (M), ``side`` (M), ``gside`` ((L + 1) × M), ``status`` (L);
    * out (float64, fresh per solve): ``x`` (n), slacks ``w`` (M), ``ticks`` (L + 1), and
      after a solve that returns OK ``status`` (L) and ``dropped`` (L) (hqp/solution.py reads
      them when asked); after one that returns OK or :data:`ROUNDING`, the answer's resolution
      and its conditioning factor (2)."""
    floats, ints = memo_sizes(M, n, L)
    f_memo = M * n + 2 * M + 10
    i_memo = HEAD + 2 * L + 1
    return (
        f_memo,
        f_memo + floats,
        i_memo,
        i_memo + ints,
        2 * M + (L + 1) * M + L,
        n + M + 3 * L + 3,
    )


@njit(cache=True)
def solve_packed(raw, fb, ib, sb, out, flags):  # pragma: no cover - compiled
    """:func:`solve` on per-structure buffers (:func:`layout`): ``raw`` holds the bytes of the
    stacked rows ``J``, then of the lower and the upper bounds (float64, row order), copied into
    ``fb``; the other arguments are views cut here, so that the call type-checks six arguments
    instead of twenty (the same arrays, the same arithmetic). Returns :func:`solve`'s code,
    :data:`BAD_ROWS` when ``raw`` is not of the structure's size, or :data:`ROUNDING` when the
    answer's resolution (:data:`ROUNDING`) exceeds the threshold ``fb[t + 8]`` (the hand-over
    test of docs/numerics.md §5a, in this call: no second dispatch)."""
    M, n, L, max_iter = ib[0], ib[1], ib[2], ib[3]
    rows = M * n + 2 * M
    if len(raw) != 8 * rows:
        return BAD_ROWS
    fb[:rows] = np.frombuffer(raw, dtype=np.float64)
    f_memo, f_end, i_memo, i_end, s_end, o_end = layout(M, n, L)
    J = fb[: M * n].reshape((M, n))
    t = M * n + 2 * M
    q = HEAD + L + 1
    g = 2 * M + (L + 1) * M
    status, dropped = sb[g:s_end], ib[q : q + L]
    code, _, ratio = solve(
        J, fb[M * n : M * n + M], fb[M * n + M : t], sb[:M], ib[HEAD:q], fb[t + 6], fb[t : t + 6],
        fb[t + 7], max_iter, sb[M : 2 * M], sb[2 * M : g].reshape((L + 1, M)), flags & WARM != 0,
        out[:n], out[n : n + M], status, dropped, fb[f_memo:f_end], ib[i_memo:i_end],
        flags & USE_MEMO != 0, out[n + M : n + M + L + 1],
    )  # fmt: skip
    o = n + M + L + 1
    if code == OK:
        out[o + 2 * L + 1] = cond = 1.0 / ratio
        out[o + 2 * L] = resolution = row_rounding(J, out[:n]) * cond
        if resolution > fb[t + 8]:
            return ROUNDING
        kind = row_kinds(fb[M * n : M * n + M], fb[M * n + M : t], sb[:M])
        row = unreadable_sign(J, kind, sb[M : 2 * M], ib[HEAD:q], out[:n], out[n : n + M],
                              fb[t + 9] * cond, fb[t + 2])  # fmt: skip
        if row >= 0:
            out[o] = row
            return UNREADABLE_SIGN
        # the Solution's status and dropped directions, the answer's own copy
        for k in range(L):
            out[o + k] = status[k]
            out[o + L + k] = dropped[k]
    return code


# numba does not see changes in the other kernel files: hqp/_jit_cache.py
_jit_cache.guard(_lock)
