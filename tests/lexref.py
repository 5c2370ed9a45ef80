"""An independent strict lexicographic solver, certified level by level (no import of hqp).

Written from the definition (docs/cascade.md): level ``k`` minimises ``‖w_k‖²`` over
``(x, w)`` with ``l_k ≤ A_k x − w ≤ u_k`` (``w = A_k x − b`` on equality rows), every higher
level locked at its optimal slack, and a final level minimises ``‖x‖²``. Unlike hqp it works in
the *full* space ``(x, ŵ)`` of each level (no nullspace basis carried between levels): locked
rows are explicit constraints ``E x = e`` / ``g_lo ≤ G x ≤ g_hi``.

Each level QP is solved by a textbook primal active-set method (Nocedal & Wright, Alg. 16.3)
from the feasible point ``(x_prev, ŵ(x_prev))``: subproblems on the working set are solved by
SVD null spaces and QR with column pivoting on rows sorted by decreasing norm. Rows are
scaled to unit norm (``ŵ = w / ‖a‖``, weights ``‖a‖²`` in the objective). The answer of
every level is then *certified* by :func:`level_certificate`: primal feasibility and KKT
stationarity with sign-correct multipliers (NNLS). A case whose reference does not certify
itself is not used to judge hqp (it is counted separately).

A level is ``(A, lower, upper)``; ``lower == upper`` marks an equality row.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from scipy.optimize import nnls

RANK_RTOL = 1e-9  #: singular values below this times the largest (unit rows) are zero
FEAS_RTOL = 1e-11  #: violation of a unit row accepted, relative to ‖x‖ (+ 1e-14)
STAT_RTOL = 1e-8  #: KKT stationarity residual accepted, relative to the gradient's terms
ACTIVE_RTOL = 1e-9  #: a row this close (relative) to a bound counts as active
MAX_ITER_PER_ROW = 30
#: The final minimum-norm level may change a level optimum by at most this fraction of the
#: exactness criterion's tolerance (``1e-8 |r| + 1e-10``) for the case to count as certified.
DRIFT_RESOLUTION = 1e-2


@dataclass
class LexRef:
    x: np.ndarray
    residuals: list[float]
    certified: bool
    worst_certificate: float = 0.0
    info: dict = field(default_factory=dict)


def _norms(A):
    peak = np.abs(A).max(axis=1) if A.size else np.zeros(A.shape[0])
    safe = np.where(peak > 0, peak, 1.0)
    return peak * np.linalg.norm(A / safe[:, None], axis=1) if A.size else peak


def _null(K, n):
    if K.shape[0] == 0:
        return np.eye(n)
    _, s, Vt = np.linalg.svd(K)
    r = int((s > RANK_RTOL * s[0]).sum()) if s.size and s[0] > 0 else 0
    return Vt[r:].T


def _lsq(B, c, scale):
    """A minimiser of ‖B u − c‖: rows sorted by decreasing norm, QR with column pivoting,
    pivots below 1e-14 · ``scale`` (the norm of the whole objective matrix) are zero."""
    if B.shape[1] == 0 or B.shape[0] == 0:
        return np.zeros(B.shape[1])
    order = np.argsort(-_norms(B), kind="stable")
    Q, R, perm = scipy.linalg.qr(B[order], mode="economic", pivoting=True)
    d = np.abs(np.diag(R))
    k = int((d > 1e-14 * scale).sum())
    u = np.zeros(B.shape[1])
    if k:
        u[perm[:k]] = scipy.linalg.solve_triangular(R[:k, :k], Q[:, :k].T @ c[order])
    return u


class _QP:
    """min ½‖D (S v) − D t‖²... in general form: min ½‖F v − h‖² s.t. lo ≤ K v ≤ hi (unit K)."""

    def __init__(self, F, h, K, lo, hi):
        self.F, self.h, self.K, self.lo, self.hi = F, h, K, lo, hi

    def obj(self, v):
        r = self.F @ v - self.h
        return 0.5 * float(r @ r)

    def grad(self, v):
        return self.F.T @ (self.F @ v - self.h)


def _active_set(qp: _QP, v: np.ndarray) -> np.ndarray:
    n = v.size
    y = qp.K @ v
    tol = FEAS_RTOL * (np.linalg.norm(v) + 1e-14)
    work: dict[int, float] = {}
    f_scale = float(np.linalg.norm(qp.F)) + 1e-300
    for i in range(qp.K.shape[0]):
        for b in (qp.lo[i], qp.hi[i]):
            if np.isfinite(b) and abs(y[i] - b) <= tol and i not in work:
                rows = [*work, i]
                if np.linalg.matrix_rank(qp.K[rows], tol=RANK_RTOL) == len(rows):
                    work[i] = b
    for _ in range(MAX_ITER_PER_ROW * (n + qp.K.shape[0] + 1)):
        W = sorted(work)
        KW = qp.K[W]
        beta = np.array([work[i] for i in W])
        vp = v + (np.linalg.lstsq(KW, beta - KW @ v, rcond=None)[0] if W else 0.0)
        N = _null(KW, n)
        target = vp + N @ _lsq(qp.F @ N, qp.h - qp.F @ vp, f_scale)
        p = target - v
        # v minimises the subproblem too when the target does not improve on it (round-off)
        size = (np.linalg.norm(qp.F) * np.linalg.norm(v) + np.linalg.norm(qp.h)) ** 2
        if qp.obj(v) - qp.obj(target) <= 1e-13 * qp.obj(v) + 1e-26 * size:
            c = _col_scale(qp.F)  # judge every variable on its own scale (Jacobi)
            g = qp.grad(v) / c
            if W:
                Ks = KW.T / c[:, None]
                Ks = Ks / np.maximum(np.linalg.norm(Ks, axis=0), 1e-300)
                lam = np.linalg.lstsq(Ks, g, rcond=None)[0]
            else:
                lam = np.zeros(0)
            scale = STAT_RTOL * _gscale(qp, v, c)
            bad = [
                i
                for i, li in zip(W, lam, strict=True)
                if qp.lo[i] != qp.hi[i]
                and ((work[i] == qp.lo[i] and li < -scale) or (work[i] == qp.hi[i] and li > scale))
            ]
            if not bad:
                bad = _profitable_release(qp, v, work, lam, W)
            if not bad:
                return v
            del work[bad[0]]
            continue
        Kp, y = qp.K @ p, qp.K @ v
        alpha, block = 1.0, None
        for i in range(qp.K.shape[0]):
            if i in work or abs(Kp[i]) <= 1e-14 * np.linalg.norm(p):
                continue
            b = qp.hi[i] if Kp[i] > 0 else qp.lo[i]
            if np.isfinite(b):
                a = max((b - y[i]) / Kp[i], 0.0)
                if a < alpha:
                    alpha, block = a, i
        v = v + alpha * p
        if block is not None:
            work[block] = qp.hi[block] if Kp[block] > 0 else qp.lo[block]
    return v


def _profitable_release(qp: _QP, v, work, lam, W) -> list[int]:
    """Rows whose multiplier has the wrong sign by less than the tolerance, yet whose release
    lowers the objective by more than round-off (the first one, as a list).

    A multiplier test is normwise: a slack weighted 1e-8 of another hides a wrong sign in the
    heavy slack's round-off. The objective decides: release the row if the minimiser on the
    working set without it leaves the bound inward and is strictly better.
    """
    n = v.size
    f_scale = float(np.linalg.norm(qp.F)) + 1e-300
    size = (np.linalg.norm(qp.F) * np.linalg.norm(v) + np.linalg.norm(qp.h)) ** 2
    for i, li in zip(W, lam, strict=True):
        if qp.lo[i] == qp.hi[i]:
            continue
        held_low = work[i] == qp.lo[i]
        if (held_low and li >= 0) or (not held_low and li <= 0):
            continue
        rest = [j for j in W if j != i]
        KW = qp.K[rest]
        beta = np.array([work[j] for j in rest])
        vp = v + (np.linalg.lstsq(KW, beta - KW @ v, rcond=None)[0] if rest else 0.0)
        N = _null(KW, n)
        target = vp + N @ _lsq(qp.F @ N, qp.h - qp.F @ vp, f_scale)
        inward = qp.K[i] @ (target - v)
        if (inward > 0) != held_low:
            continue
        if qp.obj(v) - qp.obj(target) > 1e-13 * qp.obj(v) + 1e-26 * size:
            return [i]
    return []


def _col_scale(F):
    """Column norms of F (1 where F has none): the Jacobi scaling of the variables."""
    c = np.linalg.norm(F, axis=0) if F.size else np.ones(F.shape[1])
    return np.where(c > 0, c, 1.0)


def level_certificate(qp: _QP, v: np.ndarray) -> float:
    """0 when v is feasible and KKT-stationary; else the relative defect (larger is worse).

    Stationarity is judged in Jacobi-scaled variables, so that a variable whose objective
    weight is 1e-12 of the others is judged on its own scale.
    """
    y = qp.K @ v
    scale = np.linalg.norm(v) + 1e-14
    viol = np.maximum(qp.lo - y, 0) + np.maximum(y - qp.hi, 0)
    feas = float(viol.max() / scale) if viol.size else 0.0
    tol = ACTIVE_RTOL * scale
    with np.errstate(invalid="ignore"):
        at_lo = np.isfinite(qp.lo) & (np.abs(y - qp.lo) <= tol)
        at_hi = np.isfinite(qp.hi) & (np.abs(y - qp.hi) <= tol)
    c = _col_scale(qp.F)
    B = np.hstack([qp.K[at_lo].T, -qp.K[at_hi].T]) / c[:, None]
    g = qp.grad(v) / c
    if B.shape[1]:
        B = B / np.maximum(np.linalg.norm(B, axis=0), 1e-300)
        res = float(nnls(B, g, maxiter=100 * B.shape[1] + 100)[1])
    else:
        res = float(np.linalg.norm(g))
    return max(feas / FEAS_RTOL, res / _gscale(qp, v, c) / STAT_RTOL)


def _gscale(qp: _QP, v, c) -> float:
    """Scale of the (Jacobi-scaled) gradient: its own terms, plus the round-off of F v
    itself (~1e-14 ‖F‖‖v‖, n·eps; ŵ carries round-off eps·‖x‖ times its weight c)."""
    Fs = qp.F / c
    f_norm = np.linalg.norm(Fs, 2) if Fs.size else 0.0
    return float(
        np.linalg.norm(Fs.T @ (Fs @ (c * v)))
        + np.linalg.norm(Fs.T @ qp.h)
        + 1e-6 * f_norm**2 * (np.linalg.norm(c * v) + c.max() * np.linalg.norm(v))
        + 1e-300
    )


def solve(levels) -> LexRef:
    """The lexicographic optimum of ``levels`` with a per-level certificate."""
    n = np.atleast_2d(levels[0][0]).shape[1] if levels else 0
    x = np.zeros(n)
    E, e = np.zeros((0, n)), np.zeros(0)
    G, glo, ghi = np.zeros((0, n)), np.zeros(0), np.zeros(0)
    residuals, worst = [], 0.0
    for A, lo, hi in levels:
        A = np.atleast_2d(np.asarray(A, float)).reshape(-1, n)
        nr = _norms(A)
        use = (nr > 0) & ((lo == hi) | np.isfinite(lo) | np.isfinite(hi))
        Ah, d = A[use] / nr[use, None], nr[use]
        lo_h, h = lo[use] / nr[use], hi[use] / nr[use]
        m = Ah.shape[0]
        # variables v = (x, ŵ); objective Σ d² ŵ²; constraints: locks and l ≤ Âx − ŵ ≤ h
        F = np.hstack([np.zeros((m, n)), np.diag(d)])
        rows = [
            np.hstack([E, np.zeros((E.shape[0], m))]),
            np.hstack([G, np.zeros((G.shape[0], m))]),
        ]
        lvl = np.hstack([Ah, -np.eye(m)])
        lvl_n = _norms(lvl) if m else np.zeros(0)
        K = np.vstack([*rows, lvl / lvl_n[:, None] if m else lvl])
        klo = np.concatenate([e, glo, lo_h / lvl_n if m else lo_h])
        khi = np.concatenate([e, ghi, h / lvl_n if m else h])
        qp = _QP(F, np.zeros(m), K, klo, khi)
        y = Ah @ x
        v0 = np.concatenate([x, y - np.clip(y, lo_h, h)])
        v = _active_set(qp, v0) if m else v0
        worst = max(worst, level_certificate(qp, v) if m else 0.0)
        x = v[:n]
        yA = A @ x
        full_w = yA - np.clip(yA, lo, hi)
        residuals.append(float(full_w @ full_w))
        # lock: rows with slack (relative) pinned at their value; the others stay inequalities
        scale = ACTIVE_RTOL * (np.linalg.norm(x) + 1e-14)
        yh = Ah @ x
        wh = yh - np.clip(yh, lo_h, h)
        pin = (lo_h == h) | (np.abs(wh) > scale)
        E, e = np.vstack([E, Ah[pin]]), np.concatenate([e, yh[pin]])
        keep = ~pin
        G = np.vstack([G, Ah[keep]])
        glo = np.concatenate([glo, np.minimum(lo_h[keep], yh[keep])])
        ghi = np.concatenate([ghi, np.maximum(h[keep], yh[keep])])
    # final level: min ½‖x‖² over the locks
    K = np.vstack([E, G])
    qp = _QP(np.eye(n), np.zeros(n), K, np.concatenate([e, glo]), np.concatenate([e, ghi]))
    x = _active_set(qp, x)
    worst = max(worst, level_certificate(qp, x))
    final = [float(np.sum((A @ x - np.clip(A @ x, lo, hi)) ** 2)) for A, lo, hi in levels]
    # The final level may only move x within the locks: the level optima must not change. The
    # change is judged at a resolution DRIFT_RESOLUTION finer than the exactness criterion
    # (1e-8 relative, 1e-10 absolute): a level optimum of 1e-20 may move by round-off 1e-16.
    drift = max(
        (abs(a - b) / (1e-8 * abs(b) + 1e-10) for a, b in zip(final, residuals, strict=True)),
        default=0.0,
    )
    certified = worst <= 1.0 and drift <= DRIFT_RESOLUTION
    return LexRef(x, final, certified=certified, worst_certificate=worst)
