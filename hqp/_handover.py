"""The kernel's tests of its own answer that hand it to the numpy cascade (docs/numerics.md
§5a): the conditioning of a level's working set, which the resolution test of the answer
multiplies its rounding by, and the held rows whose multiplier's sign is round-off.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from . import _jit_cache
from ._active_set import _row_norm, _rows_times
from ._linalg import kept_pivot_ratio, pivoted_qr


@njit(cache=True)
def working_set_ratio(J, kind, a, b, side, gidx, ng, gs, Z, rank_tol):  # pragma: no cover
    """:func:`hqp._linalg.kept_pivot_ratio` of the rows that fix the level's answer — its held
    locks and its least-squares rows, as unit rows on ``Z`` — the conditioning of the working
    set's solve, which the pinned rows' ratio (:func:`_lock`) does not see: three held rows of
    a level whose unit rows have σ_min = 8.8e-6 left a level above at 1.5e-8 of residual, ẏ
    4.6e-3 off along that direction and the levels below 2.3e-8 relative off, with the
    conditioning estimated at 702 (fuzz ``near-singular`` 1235003771, the kernel alone)."""
    rows = np.empty(ng + b - a, dtype=np.int64)
    c = 0
    for t in range(ng):
        if gs[t] != 0:
            rows[c] = gidx[t]
            c += 1
    for i in range(a, b):
        if kind[i] <= 1 or (kind[i] == 2 and side[i - a] != 0):
            rows[c] = i
            c += 1
    if c == 0 or Z.shape[1] == 0:
        return 1.0
    JZ = _rows_times(J, rows[:c], Z)
    for t in range(c):
        nrm = _row_norm(J, rows[t])
        if nrm > 0.0:
            JZ[t] /= nrm
    _, R, _, k = pivoted_qr(JZ.T.copy(), rank_tol)
    return kept_pivot_ratio(R, k)


@njit(cache=True)
def unreadable_sign(J, kind, side, ptr, x, w, roundings, dual_tol):  # pragma: no cover - compiled
    """The first inequality row (kind 2) that its level's working set holds in a least-squares
    piece (``side ≠ 0``) whose slack is within its resolution (``|w_i| ≤ ρ_i``,
    ``ρ_i = roundings · eps · |J_i|·|x|``, ``roundings`` including the conditioning factor):
    its sign, the multiplier's, is round-off, while the gradient term that slack may hide,
    ``‖J_i‖ · ρ_i``, exceeds ``dual_tol`` times the level's largest pull, ``max_j ‖J_j‖·|w_j|``
    over its least-squares rows whose residual is resolved to ``dual_tol``
    (``dual_tol · |w_j| > ρ_j``: the certificate's relative precision; a residual of a few
    roundings is a feasible level's round-off, not a pull). -1 if none
    (:data:`hqp._kernel.UNREADABLE_SIGN`); ``kind``: :func:`hqp._kernel.row_kinds`."""
    eps = 2.220446049250313e-16
    for k in range(ptr.size - 1):
        hidden, pull, found = 0.0, 0.0, -1
        for i in range(ptr[k], ptr[k + 1]):
            if kind[i] == 3 or (kind[i] == 2 and side[i] == 0):
                continue  # not a least-squares row of the level: no gradient term
            rho = 0.0
            for j in range(x.size):
                rho += abs(J[i, j]) * abs(x[j])
            rho *= roundings * eps
            nrm = _row_norm(J, i)
            if dual_tol * abs(w[i]) > rho:
                pull = max(pull, nrm * abs(w[i]))
            elif abs(w[i]) <= rho and kind[i] == 2 and nrm * rho > hidden:
                hidden, found = nrm * rho, i
        if found >= 0 and pull > 0.0 and hidden > dual_tol * pull:
            return found
    return -1


# numba does not see changes in the other kernel files: hqp/_jit_cache.py
_jit_cache.guard(working_set_ratio)
