"""A 50-digit check of a hierarchy's level optima (mpmath; no import of hqp).

Used where double precision cannot settle a level (docs/numerics.md, §6 "What is left"): the
independent reference :mod:`lexref` is replayed level by level, and at each level's optimum it
is read which rows are held — equality rows and rows left with a slack are least-squares rows
at their target, inequality rows within ``ACTIVE_RTOL`` of a bound are held there, rows of
higher levels with a slack stay pinned at their optimal value. With those sets fixed every
level is an equality-constrained least squares, solved here in 50-digit arithmetic; the
answer is then *certified* in 50 digits by the KKT conditions of the level (stationarity, held
inequalities' multipliers of the right sign, every other lock met). A level whose optimum is 0
needs no multiplier test (nothing is below 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import lexref as L
import mpmath as mp
import numpy as np

DIGITS = 50
#: Singular values below this (relative) are zero in 50-digit arithmetic.
RANK_RTOL = mp.mpf(10) ** -35


@dataclass
class MpLevels:
    residuals: list[float]  # ‖w_k‖² per level
    certified: bool  # every level's KKT conditions hold in 50 digits
    x: np.ndarray  # the last level's optimum (a lexicographic optimum), rounded to double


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
    """The reference's point after each level (the steps of ``lexref.solve``)."""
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


def _mpf(v) -> mp.mpf:
    return mp.mpf(float(v)) if np.isfinite(v) else (mp.inf if v > 0 else mp.ninf)


def _lstsq(A, b):
    """Minimum-norm least-squares solution of ``A z = b`` (SVD, 50 digits)."""
    z = mp.matrix(A.cols, 1)
    if A.rows == 0 or A.cols == 0:
        return z
    U, S, V = mp.svd_r(A, full_matrices=False)
    top = max(S[i] for i in range(len(S)))
    for i in range(len(S)):
        if S[i] > RANK_RTOL * top:
            c = sum(U[j, i] * b[j] for j in range(A.rows)) / S[i]
            for k in range(A.cols):
                z[k] += V[i, k] * c
    return z


def _null(C, n):
    if C.rows == 0:
        return mp.eye(n)
    _, S, V = mp.svd_r(C, full_matrices=True)
    top = max(S[i] for i in range(len(S)))
    r = sum(1 for i in range(len(S)) if S[i] > RANK_RTOL * top)
    if r == n:
        return mp.matrix(n, 0)
    return mp.matrix([[V[i, k] for i in range(r, n)] for k in range(n)])


def _dot(row, x):
    return sum(row[j] * x[j] for j in range(len(row)))


def solve(levels) -> MpLevels:
    """Level optima of ``levels`` (reference form ``(A, lower, upper)``) in 50 digits."""
    with mp.workdps(DIGITS):
        return _solve(levels)


def _solve(levels) -> MpLevels:
    n = np.atleast_2d(levels[0][0]).shape[1]
    xs = _replay(levels)
    pins: list[tuple[list, mp.mpf]] = []  # rows held at their optimal value
    locks: list[tuple[list, mp.mpf, mp.mpf]] = []  # inequality rows met with zero slack
    out, certified = [], True
    last = mp.matrix(n, 1)
    for (A, lo, hi), xk in zip(levels, xs, strict=True):
        nr = L._norms(A) if A.size else np.zeros(0)
        tol = L.ACTIVE_RTOL * (np.linalg.norm(xk) + 1e-14)
        ls, held = [], [(row, val, 0) for row, val in pins]
        for row, l_, h_ in locks:
            y = float(_dot(row, xk))
            for b, side in ((l_, 1), (h_, -1)):
                if mp.isfinite(b) and abs(y - float(b)) <= tol:
                    held.append((row, b, side))
        new_locks, new_pins = [], []
        for i in range(A.shape[0]):
            finite = np.isfinite(lo[i]) or np.isfinite(hi[i])
            if nr[i] == 0 or (lo[i] != hi[i] and not finite):
                continue
            d = mp.mpf(float(nr[i]))
            row = [mp.mpf(float(a)) / d for a in A[i]]
            l_, h_ = _mpf(lo[i]) / d, _mpf(hi[i]) / d
            y = float(A[i] @ xk) / nr[i]
            if lo[i] == hi[i] or y < float(l_) - tol or y > float(h_) + tol:
                target = l_ if (lo[i] == hi[i] or y < float(l_)) else h_
                ls.append((row, target, d))
                new_pins.append(row)
                continue
            for b, side in ((l_, 1), (h_, -1)):
                if mp.isfinite(b) and abs(y - float(b)) <= tol:
                    held.append((row, b, side))
            new_locks.append((row, l_, h_))
        x, ok = _level(ls, held, n)
        certified &= ok
        for row, l_, h_ in locks + new_locks:  # every lock met
            y = _dot(row, x)
            certified &= not (y < l_ - mp.mpf(10) ** -30 or y > h_ + mp.mpf(10) ** -30)
        wk = mp.mpf(0)
        for i in range(A.shape[0]):
            y = sum(mp.mpf(float(A[i, j])) * x[j] for j in range(n))
            w = y - min(max(y, _mpf(lo[i])), _mpf(hi[i]))
            wk += w * w
        out.append(float(wk))
        pins += [(row, _dot(row, x)) for row in new_pins]
        locks += new_locks
        last = x
    return MpLevels(out, bool(certified), np.array([float(last[j]) for j in range(n)]))


def _level(ls, held, n):
    """``min Σ d²(row·x − t)²`` s.t. the held rows; ``(x, KKT holds)``."""
    C = mp.matrix([row for row, _, _ in held]) if held else mp.matrix(0, n)
    c = mp.matrix([val for _, val, _ in held]) if held else mp.matrix(0, 1)
    x = _lstsq(C, c) if held else mp.matrix(n, 1)
    N = _null(C, n)
    if ls and N.cols:
        DA = mp.matrix([[r[j] * d for j in range(n)] for r, _, d in ls])
        Db = mp.matrix([t * d for _, t, d in ls])
        x = x + N * _lstsq(DA * N, Db - DA * x)
    g = mp.matrix(n, 1)
    value = mp.mpf(0)
    for row, t, d in ls:
        res = _dot(row, x) - t
        value += d * d * res * res
        for j in range(n):
            g[j] += 2 * d * d * res * row[j]
    if value <= mp.mpf(10) ** -60 or not held:  # nothing below 0 / no constraint to sign
        return x, value <= mp.mpf(10) ** -60 or mp.norm(g) <= mp.mpf(10) ** -30
    lam = _lstsq(C.T, g)
    gnorm = mp.norm(g)
    stationary = mp.norm(C.T * lam - g) <= mp.mpf(10) ** -25 * gnorm
    signs = all(
        not (
            (side == 1 and lam[i] < -(mp.mpf(10) ** -25) * gnorm)
            or (side == -1 and lam[i] > (mp.mpf(10) ** -25) * gnorm)
        )
        for i, (_, _, side) in enumerate(held)
    )
    return x, bool(stationary and signs)
