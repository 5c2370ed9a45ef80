"""A 50-digit lexicographic solve of a hierarchy, KKT-certified level by level (mpmath; no hqp).

Used where double precision cannot settle a level (docs/numerics.md, §6). Level ``k`` of the
definition (docs/cascade.md) is, with the slacks eliminated,

    min f_k(x) = Σ_i ‖a_i‖² dist(r_i·x, [l_i, u_i])²   (r_i = a_i/‖a_i‖, unit rows)

over the optimal set of the levels above. ``f_k`` is convex and C¹, and its optimal slacks are
unique, so that set is exact and independent of the point chosen: rows left with a slack are
*pinned* (``r·x`` fixed at its optimal value), rows met with zero slack become interval
*locks* ``l ≤ r·x ≤ u``. The level is then solved by a primal-dual active-set iteration in
50-digit arithmetic: a guess of its structure (which locks are held at which bound, which rows
lie below / inside / above / on their bounds) gives an equality-constrained least squares,
solved by Householder QR with column pivoting; the lock the answer violates most is added, rows
on the wrong side re-classified, held rows whose multiplier has the wrong sign released, until
the answer is **certified** by the KKT conditions of the true (piecewise) problem: every lock
met, ``∇f_k = Hᵀλ`` in the free space with sign-correct multipliers of the held rows (cycling
or the iteration budget: not certified). Convexity makes that a global optimum, however the
structure was found. Ranks and activities follow the definition (docs/numerics.md §4: the
constants ``SEMANTIC_*`` below), the arithmetic is 50 digits. Guesses come from the double-precision
reference :mod:`lexref` (its point after each level) and, optionally, from any other double
points given (a candidate answer only suggests a structure; the certificate is this module's).
Where no guess leads to a certified optimum (the jumps from structure to structure can cycle),
a primal active-set method on the same piecewise problem is tried, from the level's feasible
start, every step stopped at the first lock or breakpoint it meets (:func:`_primal_level`).
A level whose optimum is 0 needs no multiplier test (nothing is below 0). After the judged
levels, the definition's final one (``min ‖x‖²`` over their optimal set: the level
``(I, 0, 0)``) is solved the same way, and its point is the one returned, rounded to double.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

import lexref as L
import mpmath as mp
import numpy as np

DIGITS = 50
#: QR pivots below this (relative to the largest) are zero in 50-digit arithmetic.
RANK_RTOL = mp.mpf(10) ** -35
#: The definition's rank tolerance (docs/numerics.md §4, hqp's default ``rank_tol``, lexref's
#: ``RANK_RTOL``): a direction that a level's unit rows see, in the space the levels above
#: leave free, with a pivot below this is fixed already: not pursued, and no freedom for the
#: levels below. Without it a row that is a combination of higher rows *to round-off* (the
#: ``rank-deficient`` class) is met exactly in 50 digits, and its level optimum is 0.
SEMANTIC_RANK_TOL = mp.mpf(10) ** -9
#: The definition's activity tolerance: a row whose slack at its level's optimum is below
#: this times ‖x‖ is met (a lock), as hqp's ``active_tol`` and lexref's ``ACTIVE_RTOL``.
SEMANTIC_ACTIVE_TOL = mp.mpf(10) ** -9
#: A lock violated by more than this (relative to 1 + ‖x‖) is not met.
FEAS_RTOL = mp.mpf(10) ** -30
#: A slack below this (relative to 1 + ‖x‖) is zero: the row is met (50-digit round-off).
ZERO_RTOL = mp.mpf(10) ** -35
#: Stationarity residual and multipliers accepted, relative to the gradient's terms. Not the
#: 50 digits: the data are doubles, and rows that the definition's rank takes as dependent
#: (two rows parallel in double) are 1e-17 apart in exact arithmetic; the directions it does
#: not pursue leave gradients and multipliers of that relative size (``infeasible``
#: 31000129: 2e-17). Still 1e-7 of the exactness criterion, and below double's own eps.
STAT_RTOL = mp.mpf(10) ** -15
#: Iterations of the active-set loop per guess and level.
MAX_ITER = 40
#: A row of a double guess this close (relative to ‖x‖) to a bound is taken as at the bound.
GUESS_RTOL = 1e-9


@dataclass
class MpLevels:
    residuals: list[float]  # ‖w_k‖² per level
    certified: bool  # every level's KKT conditions hold in 50 digits
    x: np.ndarray  # the minimum-norm lexicographic optimum (else the last level's), rounded
    info: dict = field(default_factory=dict)  # which guess certified each level, iterations


def exact_residuals(levels, x) -> list[float]:
    """Per-level ‖w_k‖² of the double-precision point ``x``, in exact rational arithmetic
    (:mod:`fractions`: the data and ``x`` are doubles, so every product and sum is exact), then
    rounded once to double. The yardstick of "can any double meet the criterion here"."""
    xf = [Fraction(float(v)) for v in x]
    out = []
    for A, lo, hi in levels:
        total = Fraction(0)
        for i in range(A.shape[0]):
            y = sum((Fraction(float(a)) * v for a, v in zip(A[i], xf, strict=True)), Fraction(0))
            if np.isfinite(hi[i]) and y > Fraction(float(hi[i])):
                total += (y - Fraction(float(hi[i]))) ** 2
            elif np.isfinite(lo[i]) and y < Fraction(float(lo[i])):
                total += (y - Fraction(float(lo[i]))) ** 2
        out.append(float(total))
    return out


def _replay(levels) -> list[np.ndarray]:
    """The double-precision reference's point after each level (the steps of ``lexref.solve``)."""
    n = np.atleast_2d(levels[0][0]).shape[1]
    x = np.zeros(n)
    E, e = np.zeros((0, n)), np.zeros(0)
    G, glo, ghi = np.zeros((0, n)), np.zeros(0), np.zeros(0)
    xs = []
    for A, lo, hi in levels:
        A = np.atleast_2d(np.asarray(A, float)).reshape(-1, n)
        nr = L._norms(A)
        use = (nr > 0) & ((lo == hi) | np.isfinite(lo) | np.isfinite(hi))
        Ah, d = A[use] / nr[use, None], nr[use]
        lo_h, h = lo[use] / nr[use], hi[use] / nr[use]
        m = Ah.shape[0]
        F = np.hstack([np.zeros((m, n)), np.diag(d)])
        lvl = np.hstack([Ah, -np.eye(m)])
        lvl_n = L._norms(lvl) if m else np.zeros(0)
        K = np.vstack(
            [
                np.hstack([E, np.zeros((E.shape[0], m))]),
                np.hstack([G, np.zeros((G.shape[0], m))]),
                lvl / lvl_n[:, None] if m else lvl,
            ]
        )
        klo = np.concatenate([e, glo, lo_h / lvl_n if m else lo_h])
        khi = np.concatenate([e, ghi, h / lvl_n if m else h])
        y = Ah @ x
        v0 = np.concatenate([x, y - np.clip(y, lo_h, h)])
        v = L._active_set(L._QP(F, np.zeros(m), K, klo, khi), v0) if m else v0
        x = v[:n]
        xs.append(x.copy())
        scale = L.ACTIVE_RTOL * (np.linalg.norm(x) + 1e-14)
        yh = Ah @ x
        wh = yh - np.clip(yh, lo_h, h)
        pin = (lo_h == h) | (np.abs(wh) > scale)
        E, e = np.vstack([E, Ah[pin]]), np.concatenate([e, yh[pin]])
        G = np.vstack([G, Ah[~pin]])
        glo = np.concatenate([glo, np.minimum(lo_h[~pin], yh[~pin])])
        ghi = np.concatenate([ghi, np.maximum(h[~pin], yh[~pin])])
    return xs


# -- 50-digit dense linear algebra on numpy object arrays of mpf -------------------------------


def _mpf(v) -> mp.mpf:
    return mp.mpf(float(v)) if np.isfinite(v) else (mp.inf if v > 0 else mp.ninf)


def _zeros(*shape) -> np.ndarray:
    out = np.empty(shape, dtype=object)
    out[...] = mp.mpf(0)
    return out


def _eye(n) -> np.ndarray:
    out = _zeros(n, n)
    for i in range(n):
        out[i, i] = mp.mpf(1)
    return out


def _norm(v) -> mp.mpf:
    return mp.sqrt(sum((t * t for t in v), mp.mpf(0)))


def _qrp(M, rtol=None):
    """Householder QR with column pivoting: ``M[:, perm] = Q R`` (Q square), and the rank: pivots
    at or below ``rtol`` (default ``RANK_RTOL``) times ``max(1, |R₀₀|)`` are zero."""
    rtol = RANK_RTOL if rtol is None else rtol
    A = M.copy()
    m, p = A.shape
    Q, perm = _eye(m), np.arange(p)
    top, rank = None, 0
    for k in range(min(m, p)):
        sq = [sum((t * t for t in A[k:, j]), mp.mpf(0)) for j in range(k, p)]
        j = k + max(range(len(sq)), key=sq.__getitem__)
        if j != k:
            A[:, [k, j]] = A[:, [j, k]]
            perm[[k, j]] = perm[[j, k]]
        alpha = mp.sqrt(sq[j - k])
        top = max(mp.mpf(1), alpha) if top is None else top
        if alpha == 0 or alpha <= rtol * top:
            break
        v = A[k:, k].copy()
        v[0] += alpha if v[0] >= 0 else -alpha
        beta = 2 / sum((t * t for t in v), mp.mpf(0))
        A[k:, k:] -= np.outer(v, beta * (v @ A[k:, k:]))
        Q[:, k:] -= np.outer(Q[:, k:] @ v, beta * v)
        rank = k + 1
    return Q, A, perm, rank


def _back(R, b):
    """Solve the upper-triangular ``R z = b``."""
    r = R.shape[0]
    z = _zeros(r)
    for i in range(r - 1, -1, -1):
        z[i] = (b[i] - (R[i, i + 1 :] @ z[i + 1 :] if i + 1 < r else 0)) / R[i, i]
    return z


def _forward(L_, b):
    """Solve the lower-triangular ``L z = b``."""
    r = L_.shape[0]
    z = _zeros(r)
    for i in range(r):
        z[i] = (b[i] - (L_[i, :i] @ z[:i] if i else 0)) / L_[i, i]
    return z


def _lstsq(B, f):
    """A (basic) minimiser of ``‖B z − f‖``."""
    z = _zeros(B.shape[1])
    if B.shape[0] == 0 or B.shape[1] == 0:
        return z
    Q, R, perm, r = _qrp(B)
    if r:
        z[perm[:r]] = _back(R[:r, :r], (Q[:, :r].T @ f))
    return z


def _seen(S, p):
    """Orthonormal basis (p × q) of the directions the unit rows ``S`` see above the rank
    tolerance of the definition (``SEMANTIC_RANK_TOL``), and of the rest (p × (p − q))."""
    if S.shape[0] == 0:
        return _zeros(p, 0), _eye(p)
    Q, _, _, r = _qrp(S.T, SEMANTIC_RANK_TOL)
    return Q[:, :r], Q[:, r:]


# -- one level ------------------------------------------------------------------------------


@dataclass
class _Level:
    rows: np.ndarray  # level rows, unit (object, m × n)
    lo: list  # their bounds (mpf, ±inf)
    hi: list
    d2: list  # ‖a_i‖²
    eq: list  # lower == upper


@dataclass
class _Locks:
    """Rows of the levels above met with zero slack: ``lo ≤ rows·x ≤ hi``; and the free space
    ``x = x0 + N z`` that the pinned rows leave (``N`` orthonormal, rank by the definition)."""

    rows: np.ndarray
    lo: list
    hi: list
    x0: np.ndarray
    N: np.ndarray


def _dist(y, lo, hi):
    """Signed distance of ``y`` to ``[lo, hi]`` (0 inside)."""
    return y - lo if y < lo else (y - hi if y > hi else mp.mpf(0))


def _structure(level, locks, xg):
    """A guess of the level's structure at the double point ``xg``: held locks ``{i: side}``
    (+1 lower, −1 upper) and each level row's side (−1 below, 0 inside, +1 above)."""
    tol = GUESS_RTOL * (np.linalg.norm(xg) + 1e-14)
    held = {}
    for i in range(locks.rows.shape[0]):
        y = float(np.dot([float(t) for t in locks.rows[i]], xg))
        for b, side in ((locks.lo[i], 1), (locks.hi[i], -1)):
            if mp.isfinite(b) and abs(y - float(b)) <= tol:
                held[i] = side
    seg = []
    for i in range(level.rows.shape[0]):
        y = float(np.dot([float(t) for t in level.rows[i]], xg))
        if level.eq[i] or (mp.isfinite(level.lo[i]) and y < float(level.lo[i]) - tol):
            seg.append(-1)
        elif mp.isfinite(level.hi[i]) and y > float(level.hi[i]) + tol:
            seg.append(1)
        else:
            seg.append(0)
    return held, seg


def _solve_structure(level, locks, held, seg):
    """``min Σ d²(r·x − t)²`` over the rows off their bounds (``seg``), ``x = x0 + T y`` (``T``:
    the free directions these rows and the held locks see), the held locks at their bounds.

    Rank by the definition at each stage (the held rows, then the least-squares rows in what
    the held rows leave): two rows parallel in double are, in 50 digits, 1e-17 apart, and
    meeting both exactly would take a step of 1e16. Returns ``x`` and what the multipliers
    need: ``T``, the QR of the held rows in ``y`` and the basis ``K V`` of the directions the
    least-squares rows pursue (where stationarity is judged)."""
    N = locks.N
    if N.shape[1] == 0:  # every direction fixed above: the level only reads its residual
        return locks.x0.copy(), (N, None, _zeros(0, 0))
    ls = [i for i, s in enumerate(seg) if abs(s) == 1]
    n_locks = locks.rows.shape[0]
    rows = {i: locks.rows[i] for i in held}
    value = {i: locks.lo[i] if held[i] > 0 else locks.hi[i] for i in held}
    for j, s in enumerate(seg):  # level rows held on a bound with zero slack
        if abs(s) == 2:
            rows[n_locks + j] = level.rows[j]
            value[n_locks + j] = level.lo[j] if s < 0 else level.hi[j]
    hold = [i for i in rows if _norm(rows[i] @ N) > SEMANTIC_RANK_TOL]  # else constant
    held_rows = np.array([rows[i] for i in hold], dtype=object).reshape(len(hold), N.shape[0])
    S = np.vstack([level.rows[ls] @ N, held_rows @ N]).reshape(-1, N.shape[1])
    V, _ = _seen(S, N.shape[1])
    T = N @ V
    x = locks.x0.copy()
    q = T.shape[1]
    K, qr = _eye(q), None
    y = _zeros(q)
    if hold and q:
        H = held_rows @ T
        b = np.array([value[i] - rows[i] @ x for i in hold], dtype=object)
        Q, R, perm, r = _qrp(H.T, SEMANTIC_RANK_TOL)
        if r:
            y = Q[:, :r] @ _forward(R[:r, :r].T, b[perm[:r]])
        K, qr = Q[:, r:], (Q, R, perm, r, hold)
    KV = K[:, :0]
    if ls and K.shape[1]:
        B = level.rows[ls] @ T @ K
        V2, _ = _seen(B, K.shape[1])
        KV = K @ V2
        D = np.array([mp.sqrt(level.d2[i]) for i in ls], dtype=object)
        A = (level.rows[ls] @ T) * D[:, None]
        t = np.array([(level.lo[i] if seg[i] < 0 else level.hi[i]) for i in ls], dtype=object)
        r0 = D * (t - level.rows[ls] @ x) - A @ y
        y = y + KV @ _lstsq(A @ KV, r0)
    return x + T @ y, (T, qr, KV)


def _gradient(level, x, scale):
    """∇f at ``x`` (the true piecewise f), the scale of its terms, and whether every slack is
    zero to round-off (then f = 0 is the optimum)."""
    g = _zeros(x.shape[0])
    gscale, small = mp.mpf(0), True
    for i in range(level.rows.shape[0]):
        w = _dist(level.rows[i] @ x, level.lo[i], level.hi[i])
        if w != 0:
            g = g + (2 * level.d2[i] * w) * level.rows[i]
            gscale += abs(2 * level.d2[i] * w)
            small = small and abs(w) <= ZERO_RTOL * scale
    return g, gscale, small


def _level(level, locks, held, seg):
    """The primal-dual active-set loop from a guessed structure: ``(x, certified, iterations)``.

    A level row is fitted to a bound (``seg`` ±1), free (0) or held on a bound with zero slack
    (−2 lower, +2 upper): a row fitted to its bound that the answer leaves inside, with the
    rows free that it crossed, lies on its bound at the optimum (f is C¹ there: its
    multiplier must vanish)."""
    held, seg, seen = dict(held), list(seg), set()
    x = locks.x0
    n_locks = locks.rows.shape[0]
    movable = [_norm(locks.rows[i] @ locks.N) > SEMANTIC_RANK_TOL for i in range(n_locks)]
    for it in range(MAX_ITER):
        key = (tuple(sorted(held.items())), tuple(seg))
        if key in seen:
            return x, False, it  # cycling
        seen.add(key)
        x, (T, qr, KV) = _solve_structure(level, locks, held, seg)
        scale = 1 + _norm(x)
        changed = _hold_most_violated(locks, movable, held, x, scale)
        for i in range(level.rows.shape[0]):  # rows on the other side of a bound re-classified
            if level.eq[i] or abs(seg[i]) == 2:
                continue
            side = _side(level, i, x, scale)
            if side == seg[i] or (side == 0 and _at(level, i, x, seg[i], scale)):
                continue  # (a row fitted to its bound may end on it: w = 0)
            seg[i] = 2 * seg[i] if side == 0 else side  # fitted, ends inside: on its bound
            changed = True
        if changed:
            continue
        if not _meets_locks(locks, movable, x, scale):
            return x, False, it + 1  # a held lock the rank left out is violated: degenerate
        if _release_off_bound(locks, held, x, scale):
            continue
        g, gscale, small = _gradient(level, x, scale)
        if small:
            return x, True, it + 1  # every slack is 0: nothing is below it
        lam, stat = _multipliers(qr, T.T @ g, KV)
        if stat > STAT_RTOL * gscale:
            return x, False, it + 1
        if _dual_step(held, seg, lam, qr, T.T @ g, n_locks, gscale) == "optimal":
            return x, True, it + 1
    return x, False, MAX_ITER


def _dual_step(held, seg, lam, qr, Tg, n_locks, gscale) -> str:
    """At a stationary point with multipliers ``lam``: release the held lock whose multiplier
    has the most wrong sign (``"released"``), else move the held level row whose multiplier
    does not vanish (``"moved"``), else ``"optimal"``. Where the held rows are dependent (a
    degenerate vertex) λ is not unique, and a basic one with a wrong sign proves nothing: a
    sign-correct one is looked for before any lock is released."""
    wrong = _wrong_sign(held, lam, gscale)
    if wrong is not None and qr is not None and qr[3] < len(qr[4]):
        signed = _signed_multipliers(qr, Tg, held, n_locks, gscale)
        if signed is not None:
            lam, wrong = signed, None
    if wrong is not None:
        del held[wrong]
        return "released"
    row = _off_bound(seg, lam, n_locks, gscale)
    if row is None:
        return "optimal"
    seg[row[0]] = row[1]
    return "moved"


def _primal_level(level, locks):
    """The level by a primal active-set method (Nocedal & Wright, Alg. 16.3) on the piecewise
    problem, from the level's feasible start ``locks.x0``: ``(x, certified, iterations)``.

    The fallback of :func:`_level`, whose jumps from one guessed structure to the next can
    cycle (a narrow interval released inward at one bound, crossed to beyond the other, the
    locks it moved then held, and back). Here every step goes from the current point towards
    the minimiser of the current structure and stops at the first lock it would violate or
    the first bound a level row would cross (a breakpoint of f): that lock is held, that row
    held on the bound it reached (±2), and the multipliers say where it goes next (out:
    fitted; in: free). f never increases, so a structure is not met twice but at a degenerate
    vertex (a step of length 0; cycling there: not certified). The certificate is the same
    KKT test as :func:`_level`'s, the budget the same ``MAX_ITER`` iterations (steps and
    releases)."""
    x = locks.x0
    n_locks = locks.rows.shape[0]
    movable = [_norm(locks.rows[i] @ locks.N) > SEMANTIC_RANK_TOL for i in range(n_locks)]
    scale = 1 + _norm(x)
    tol = ZERO_RTOL * scale
    held = {}
    for i in range(n_locks):
        y = locks.rows[i] @ x
        for b, side in ((locks.lo[i], 1), (locks.hi[i], -1)):
            if movable[i] and i not in held and mp.isfinite(b) and abs(y - b) <= tol:
                held[i] = side
    seg = []
    for i in range(level.rows.shape[0]):
        side = _side(level, i, x, scale)
        if level.eq[i]:
            seg.append(-1)
        elif side == 0 and _at(level, i, x, -1, scale):
            seg.append(-2)
        elif side == 0 and _at(level, i, x, 1, scale):
            seg.append(2)
        else:
            seg.append(side)
    seen = set()
    for it in range(MAX_ITER):
        target, (T, qr, KV) = _solve_structure(level, locks, held, seg)
        p = target - x
        if _norm(p) > tol:
            alpha, block = _ratio_test(level, locks, movable, held, seg, x, p)
            if alpha == 0:  # a degenerate vertex: the structure changes, the point does not
                key = (tuple(sorted(held.items())), tuple(seg), "blocked")
                if key in seen:
                    return x, False, it + 1  # cycling there
                seen.add(key)
            x = x + alpha * p
            if block is not None:
                kind, i, side = block
                if kind == "lock":
                    held[i] = side
                else:
                    seg[i] = 2 * side
                continue
        x = target
        scale = 1 + _norm(x)
        if not _meets_locks(locks, movable, x, scale):
            return x, False, it + 1
        g, gscale, small = _gradient(level, x, scale)
        if small:
            return x, True, it + 1
        lam, stat = _multipliers(qr, T.T @ g, KV)
        if stat > STAT_RTOL * gscale:
            return x, False, it + 1
        key = (tuple(sorted(held.items())), tuple(seg), "stationary")
        if key in seen:
            return x, False, it + 1
        seen.add(key)
        if _dual_step(held, seg, lam, qr, T.T @ g, n_locks, gscale) == "optimal":
            return x, True, it + 1
    return x, False, MAX_ITER


def _ratio_test(level, locks, movable, held, seg, x, p):
    """How far along ``p`` from ``x`` (at most 1) no unheld lock is violated and no level row
    leaves its piece of f (``seg``: below, inside, above its bounds); and what blocks it:
    ``("lock" | "row", index, side)`` (side −1 lower, +1 upper for a row; the held side of a
    lock), or None."""
    alpha, block = mp.mpf(1), None
    for i in range(locks.rows.shape[0]):
        if not movable[i] or i in held:
            continue
        dy = locks.rows[i] @ p
        y = locks.rows[i] @ x
        if dy > 0 and mp.isfinite(locks.hi[i]):
            a = max((locks.hi[i] - y) / dy, mp.mpf(0))
            if a < alpha:
                alpha, block = a, ("lock", i, -1)
        elif dy < 0 and mp.isfinite(locks.lo[i]):
            a = max((locks.lo[i] - y) / dy, mp.mpf(0))
            if a < alpha:
                alpha, block = a, ("lock", i, 1)
    for i in range(level.rows.shape[0]):
        if level.eq[i] or abs(seg[i]) == 2:
            continue
        dy = level.rows[i] @ p
        y = level.rows[i] @ x
        # the bound the row meets leaving its piece: below → lo (up), inside → lo/hi, above → hi
        if dy > 0 and seg[i] <= 0:
            b, side = (level.lo[i], -1) if seg[i] < 0 else (level.hi[i], 1)
        elif dy < 0 and seg[i] >= 0:
            b, side = (level.hi[i], 1) if seg[i] > 0 else (level.lo[i], -1)
        else:
            continue
        if mp.isfinite(b):
            a = max((b - y) / dy, mp.mpf(0))
            if a < alpha:
                alpha, block = a, ("row", i, side)
    return alpha, block


def _meets_locks(locks, movable, x, scale) -> bool:
    """Every lock the free space can move is met (to ``FEAS_RTOL``)."""
    tol = FEAS_RTOL * scale
    for i in range(locks.rows.shape[0]):
        y = locks.rows[i] @ x
        if movable[i] and (y < locks.lo[i] - tol or y > locks.hi[i] + tol):
            return False
    return True


def _release_off_bound(locks, held, x, scale) -> bool:
    """Release the held locks that ``x`` leaves off their bound (beyond the definition's
    activity tolerance); False if every held lock is on it.

    More held locks than free directions (a degenerate guess) are imposed only as far as
    they are independent: the dependent one is not solved for and may end inside its
    interval, where it is no constraint and may carry no multiplier. Left held, the
    sign-correct multipliers of :func:`_signed_multipliers` could lean on it and certify a
    point that is not optimal (fuzz ``scaled`` 1235004547, level 10: a lock 288 inside its
    bound, its multiplier 2.3e4, the certified value 3.84e7 where 3.26e7 is feasible)."""
    tol = SEMANTIC_ACTIVE_TOL * scale
    off = []
    for i, side in held.items():
        bound = locks.lo[i] if side > 0 else locks.hi[i]
        if abs(locks.rows[i] @ x - bound) > tol:
            off.append(i)
    for i in off:
        del held[i]
    return bool(off)


def _hold_most_violated(locks, movable, held, x, scale) -> bool:
    """Hold the lock the answer violates most (one at a time: adding every violated lock at
    once cycled on degenerate vertices); False if none is violated."""
    worst, which = FEAS_RTOL * scale, None
    for i in range(locks.rows.shape[0]):
        if not movable[i]:
            continue  # constant in the free space (the definition's rank): as it was
        y = locks.rows[i] @ x
        for excess, side in ((locks.lo[i] - y, 1), (y - locks.hi[i], -1)):
            if excess > worst and held.get(i) != side:
                worst, which = excess, (i, side)
    if which is None:
        return False
    held[which[0]] = which[1]
    return True


def _off_bound(seg, lam, n_locks, gscale):
    """A level row held on a bound whose multiplier does not vanish, and where it goes: out
    (fitted to the bound, when moving out lowers f) or in (free). ``(row, new seg)`` or None."""
    worst, which = STAT_RTOL * gscale, None
    for j, s in enumerate(seg):
        if abs(s) != 2:
            continue
        lj = lam.get(n_locks + j, mp.mpf(0))
        if abs(lj) > worst:
            # at the lower bound (s = −2), ∇f = λ r: λ > 0 → f falls outward (down): fitted
            out = (lj > 0) == (s < 0)
            worst, which = abs(lj), (j, s // 2 if out else 0)
    return which


def _side(level, i, x, scale) -> int:
    """Where row ``i`` lies at ``x``: −1 below its lower bound, +1 above its upper, 0 on or in."""
    y = level.rows[i] @ x
    if y < level.lo[i] - ZERO_RTOL * scale:
        return -1
    return 1 if y > level.hi[i] + ZERO_RTOL * scale else 0


def _at(level, i, x, side, scale) -> bool:
    """Row ``i`` is on its bound of side ``side`` (to round-off)."""
    if side == 0:
        return False
    b = level.lo[i] if side < 0 else level.hi[i]
    return abs(level.rows[i] @ x - b) <= ZERO_RTOL * scale


def _multipliers(qr, g, KV):
    """A basic solution of ``Hᵀλ = g`` (``H`` the held rows in the free coordinates; λ per held
    lock, 0 for dependent ones) and the stationarity residual: the part of ``g`` along the
    directions the least-squares rows pursue (``KV``; the others are fixed by the definition's
    rank, not minimised)."""
    lam: dict = {}
    if qr is not None:
        Q, R, perm, r, hold = qr
        qg = Q.T @ g
        lam = dict.fromkeys(hold, mp.mpf(0))
        if r:
            for j, v in zip(perm[:r], _back(R[:r, :r], qg[:r]), strict=True):
                lam[hold[j]] = v
    return lam, _norm(KV.T @ g)


def _signed_multipliers(qr, g, held, n_locks, gscale):
    """Multipliers of sign-correct ``λ`` on dependent held rows, or None if there are none.

    ``Hᵀλ = g`` (in the held rows' span, as :func:`_multipliers`) with ``side · λ_i ≥ 0`` for
    every held lock and ``λ`` free for level rows on a bound: a non-negative least squares
    (Lawson & Hanson) in 50 digits, accepted when its residual is below ``STAT_RTOL`` of the
    gradient's terms. With more held rows than the free space has directions (a degenerate
    vertex: four locks through one point of a 3-dimensional space) the basic solution of
    :func:`_multipliers` sets one multiplier to 0 and can give another the wrong sign where a
    sign-correct combination exists; releasing that lock left the vertex and every guess
    failed (fuzz ``near-singular`` 2712008141, level 7)."""
    Q, R, perm, r, hold = qr
    b = (Q.T @ g)[:r]
    side = [held[hold[j]] if hold[j] < n_locks else 0 for j in perm]  # 0: sign free
    C = R[:r, :] * np.array([s if s else 1 for s in side], dtype=object)[None, :]
    free = {j for j, s in enumerate(side) if s == 0}
    tol = STAT_RTOL * gscale
    mu = _nnls(C, b, free, tol)
    if mu is None or _norm(C @ mu - b) > tol:
        return None
    pairs = enumerate(zip(perm, side, strict=True))
    return {hold[j]: (s if s else 1) * mu[c] for c, (j, s) in pairs}


def _nnls(C, b, free, tol):
    """``min ‖C μ − b‖`` with ``μ_j ≥ 0`` for ``j`` not in ``free`` (Lawson & Hanson's active
    set, 50 digits); None if it does not settle within ``MAX_ITER`` steps."""
    h = C.shape[1]
    inside, mu = set(free), _zeros(h)

    def solve_on(cols):
        s = _zeros(h)
        if cols:
            s[cols] = _lstsq(C[:, cols], b)
        return s

    mu = solve_on(sorted(inside))
    for _ in range(MAX_ITER):
        w = C.T @ (b - C @ mu)
        out = [j for j in range(h) if j not in inside and w[j] > tol]
        if not out:
            return mu
        inside.add(max(out, key=lambda j: w[j]))
        for _ in range(h + 1):
            cols = sorted(inside)
            s = solve_on(cols)
            bad = [j for j in cols if j not in free and s[j] <= 0]
            if not bad:
                mu = s
                break
            alpha = min((mu[j] / (mu[j] - s[j]) if mu[j] != s[j] else mp.mpf(0)) for j in bad)
            mu = mu + alpha * (s - mu)
            inside -= {j for j in cols if j not in free and mu[j] <= 0}
            for j in range(h):
                if j not in inside:
                    mu[j] = mp.mpf(0)
        else:
            return None
    return None


def _wrong_sign(held, lam, gscale):
    """The held lock whose multiplier has the most wrong sign (beyond round-off), or None.
    For ``min f`` s.t. ``r·x ≥ l`` held, ``∇f = λ r`` with ``λ ≥ 0`` (≤ 0 at an upper bound).
    A held lock that the free space cannot move (no multiplier) is released."""
    worst, which = STAT_RTOL * gscale, None
    for i, side in held.items():
        if i not in lam:
            return i  # constant in the free space
        bad = -side * lam[i]
        if bad > worst:
            worst, which = bad, i
    return which


# -- the hierarchy --------------------------------------------------------------------------


def solve(levels, guesses=()) -> MpLevels:
    """Level optima of ``levels`` (reference form ``(A, lower, upper)``) in 50 digits.

    ``guesses``: extra double points (e.g. answers to judge) whose structure is tried at a level
    where the reference's point does not lead to a certified optimum."""
    with mp.workdps(DIGITS):
        return _solve(levels, [np.asarray(g, float) for g in guesses])


def _unit_level(A, lo, hi):
    nr = L._norms(A) if A.size else np.zeros(0)
    keep = [
        i
        for i in range(A.shape[0])
        if nr[i] > 0 and (lo[i] == hi[i] or np.isfinite(lo[i]) or np.isfinite(hi[i]))
    ]
    rows, los, his, d2, eq = [], [], [], [], []
    for i in keep:
        d = mp.mpf(float(nr[i]))
        rows.append([mp.mpf(float(a)) / d for a in A[i]])
        los.append(_mpf(lo[i]) / d)
        his.append(_mpf(hi[i]) / d)
        d2.append(d * d)
        eq.append(bool(lo[i] == hi[i]))
    n = A.shape[1]
    arr = np.array(rows, dtype=object).reshape(len(rows), n)
    return _Level(arr, los, his, d2, eq)


def _solve(levels, guesses) -> MpLevels:
    n = np.atleast_2d(levels[0][0]).shape[1]
    final = (np.eye(n), np.zeros(n), np.zeros(n))  # the definition's last level: min ‖x‖²
    xs = _replay([*levels, final])
    locks = _Locks(_zeros(0, n), [], [], _zeros(n), _eye(n))
    out, how = [], []
    x = locks.x0
    for k, (A, lo, hi) in enumerate(levels):
        A = np.atleast_2d(np.asarray(A, float)).reshape(-1, n)
        level = _unit_level(A, lo, hi)
        x, ok, its = _solve_level(level, locks, [xs[k], *guesses])
        if not ok:
            return MpLevels(out, False, _double(x), {"levels": how, "failed_level": k})
        how.append(its)
        out.append(_full_residual(A, lo, hi, x))
        locks = _next_locks(level, locks, x)
    # The point: the minimum-norm one of the last level's optimal set (docs/cascade.md), the
    # one the solvers return; where that level does not certify, the last level's optimum.
    x_norm, ok, its = _solve_level(_unit_level(*final), locks, [xs[-1], *guesses])
    info = {"levels": how, "minimum_norm": its if ok else None}
    return MpLevels(out, True, _double(x_norm if ok else x), info)


def _solve_level(level, locks, starts):
    """The level's optimum from the structures of the double points ``starts`` in turn, then
    by the primal fallback: ``(x, certified, how)`` (which start, or ``"primal"``, and the
    iterations)."""
    x = locks.x0
    for g_i, xg in enumerate(starts):
        held, seg = _structure(level, locks, xg)
        x, ok, its = _level(level, locks, held, seg)
        if ok:
            return x, True, (g_i, its)
    x, ok, its = _primal_level(level, locks)
    return x, ok, ("primal", its)


def _next_locks(level, locks, x) -> _Locks:
    """Lock the level at its optimum ``x``: rows left with a slack (and equality rows) pinned —
    the free space loses what they see (rank by the definition) —, the others become locks.

    A slack counts by the definition's activity tolerance (``SEMANTIC_ACTIVE_TOL`` relative
    to ‖x‖, hqp's ``active_tol`` and lexref's ``ACTIVE_RTOL``), the lock's bounds widened to
    the value met: the directions the definition's rank does not pursue leave slacks of
    1e-17 (two rows parallel in double), and pinning such a row took a free direction from
    every level below."""
    tol = SEMANTIC_ACTIVE_TOL * _norm(x)
    pinned, rows, lo, hi = [], [], [], []
    for i in range(level.rows.shape[0]):
        y = level.rows[i] @ x
        w = _dist(y, level.lo[i], level.hi[i])
        if level.eq[i] or abs(w) > tol:
            pinned.append(i)
        else:
            rows.append(level.rows[i])
            lo.append(min(level.lo[i], y))
            hi.append(max(level.hi[i], y))
    N = locks.N
    if pinned and N.shape[1]:
        _, rest = _seen(level.rows[pinned] @ N, N.shape[1])
        N = N @ rest
    new = np.array(rows, dtype=object).reshape(len(rows), x.shape[0])
    return _Locks(np.vstack([locks.rows, new]), locks.lo + lo, locks.hi + hi, x, N)


def _full_residual(A, lo, hi, x) -> float:
    """‖w_k‖² of the original rows at ``x`` (50 digits), rounded to double."""
    total = mp.mpf(0)
    for i in range(A.shape[0]):
        y = sum((mp.mpf(float(A[i, j])) * x[j] for j in range(A.shape[1])), mp.mpf(0))
        w = _dist(y, _mpf(lo[i]), _mpf(hi[i]))
        total += w * w
    return float(total)


def _double(x) -> np.ndarray:
    return np.array([float(v) for v in x])
