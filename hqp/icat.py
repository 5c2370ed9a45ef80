"""iCAT task-priority inverse kinematics (Simetti & Casalino 2016), exactly as the course code.

docs/icat.md. For a task ``(A, J, ẋ)`` and the state ``(Q, ρ)`` left by higher priorities:

* ``X = J Q``; ``P(X, A, Q) = RegPinv(XᵀAAX + Xᵀ(I−A)AX + η(I−Q)ᵀ(I−Q), λ, thr) · XᵀAA``;
* ``P1 = P(X, A, Q)``, ``P2 = P(X, A, I)``, ``W = X P1``;
* ``Q ← Q (I − P2 X)``, ``ρ ← (I − Q P2 W J) ρ + Q P2 W ẋ`` (with the old ``Q``).

A step starts from ``ρ = 0, Q = I``, runs every task in priority order and ends with the damping
task ``(I, I, ẋ = 0)``; the result is ``ẏ = ρ``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from . import hierarchy
from .bells import dec
from .errors import ConfigurationError, NonFiniteError, ShapeError
from .hierarchy import Level
from .solution import Solution
from .tasks import DEFAULT_ICAT_PARAMS

#: Parameters (λ, threshold, η) of the final damping task (docs/icat.md).
DAMPING_PARAMS: tuple[float, float, float] = DEFAULT_ICAT_PARAMS


def reg_pinv(M, lam: float, threshold: float) -> np.ndarray:
    """SVD-regularised pseudo-inverse: ``σ⁺ = σ / (σ² + Dec(0, thr, 0, λ, σ))``."""
    M = np.asarray(M, dtype=float)
    try:
        U, s, Vt = np.linalg.svd(M, full_matrices=False)
    except np.linalg.LinAlgError as exc:  # entries ~1e300 overflow to inf inside iCAT's products
        raise NonFiniteError(
            "iCAT: the regularised matrix overflowed (task entries too large for iCAT's "
            "products; keep them below ~1e150)"
        ) from exc
    p = dec(0.0, threshold, 0.0, lam, s)
    s_inv = s / (s * s + p)
    return (Vt.T * s_inv) @ U.T


def icat_pinv(X, A, Q, lam: float, threshold: float, priority_weight: float) -> np.ndarray:
    """iCAT pseudo-inverse ``P(X, A, Q, λ, thr, η)`` of docs/icat.md (``A`` diagonal as a
    vector). ``priority_weight`` is η, the weight of ``η‖(I − Q)ẏ‖²``: the cost of moving along
    directions that the higher levels already use."""
    X = np.asarray(X, dtype=float)
    a = _diagonal(A, X.shape[0])
    n = X.shape[1]
    I_Q = np.eye(n) - Q
    XtAA = X.T * (a * a)
    M = XtAA @ X + (X.T * ((1.0 - a) * a)) @ X + priority_weight * (I_Q.T @ I_Q)
    return reg_pinv(M, lam, threshold) @ XtAA


def icat_task(A, J, Q, rho, xdot, lam=1e-4, threshold=1e-2, priority_weight=10.0):
    """One iCAT task: returns the updated ``(Q, ρ)`` (docs/icat.md). ``A``: vector or m×m
    diagonal."""
    J = np.asarray(J, dtype=float)
    Q = np.asarray(Q, dtype=float)
    rho = np.asarray(rho, dtype=float)
    xdot = np.asarray(xdot, dtype=float).reshape(-1)
    m, n = J.shape
    if Q.shape != (n, n) or rho.shape != (n,) or xdot.shape != (m,):
        raise ShapeError(
            f"icat_task: J is {m}×{n}, so Q must be {n}×{n}, rho ({n},) and xdot ({m},); "
            f"got Q {Q.shape}, rho {rho.shape}, xdot {xdot.shape}"
        )
    a = _diagonal(A, m)
    X = J @ Q
    P1 = icat_pinv(X, a, Q, lam, threshold, priority_weight)
    P2 = icat_pinv(X, a, np.eye(n), lam, threshold, priority_weight)
    W = X @ P1
    QP2W = Q @ P2 @ W
    rho_new = rho - QP2W @ (J @ rho) + QP2W @ xdot
    Q_new = Q @ (np.eye(n) - P2 @ X)
    return Q_new, rho_new


def _diagonal(A, m: int) -> np.ndarray:
    a = np.asarray(A, dtype=float)
    if a.ndim == 2:
        a = np.diag(a)
    a = a.reshape(-1)
    if a.shape != (m,):
        raise ShapeError(
            f"activation must have {m} entries (or be {m}×{m}), got shape {np.shape(A)}"
        )
    return a


class ICAT:
    """iCAT solver with the same ``solve(levels)`` interface as :class:`hqp.CascadeQP`.

    Each level's tasks are stacked into one ``icat_task`` call (their ``icat`` parameters must
    agree); equality tasks track ``target``, inequality tasks their ``reference``; each row is
    weighted by its task's ``activation``. The damping task ends the step.
    """

    backend = "icat"
    transitions = "phase"  # hqp.protocol: one hierarchy, activations phased

    def __init__(self, damping: tuple[float, float, float] = DAMPING_PARAMS):
        self.damping = damping

    def __repr__(self) -> str:
        return "ICAT()"

    def solve(self, levels: Sequence[Level]) -> Solution:
        start = time.perf_counter()
        n = hierarchy.validate(levels)
        stacked = [hierarchy.stack(level, n) for level in levels]
        Q, rho = np.eye(n), np.zeros(n)
        for k, level in enumerate(stacked, start=1):
            if level.J.shape[0] == 0:  # an empty level asks for nothing
                continue
            lam, thr, priority_weight = level_params(k, level.tasks)
            a = np.concatenate([t.activation for t in level.tasks])
            xdot = np.concatenate([t.reference for t in level.tasks])
            Q, rho = icat_task(a, level.J, Q, rho, xdot, lam, thr, priority_weight)
        lam, thr, priority_weight = self.damping
        Q, rho = icat_task(np.ones(n), np.eye(n), Q, rho, np.zeros(n), lam, thr, priority_weight)
        return Solution(
            x=rho,
            slacks=[s.residual(rho) for s in stacked],
            status=["icat"] * len(stacked),
            backend="icat",
            solve_time=time.perf_counter() - start,
            extras={"Q": Q},
        )


def level_params(k: int, tasks) -> tuple[float, float, float]:
    """The common ``(λ, threshold, η)`` of level ``k``'s tasks (they must agree)."""
    params = {t.icat for t in tasks}
    if len(params) > 1:
        names = ", ".join(f"{t.name}={t.icat}" for t in tasks)
        raise ConfigurationError(f"level {k}: tasks have different iCAT parameters ({names})")
    return params.pop()
