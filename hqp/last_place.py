"""The last places of the answer: a search among the doubles next to the refined ``ẏ``.

A row of norm 1.8e6 at ``‖ẏ‖`` = 1.8e6 moves by 2.8e-4 per unit in the last place of ``ẏ``
(its own rounding, ``eps · |J_i|·|ẏ|``), while the exactness criterion's 1e-10 absolute on
``‖w_k‖²`` is a residual of 1e-5: a level at its optimum 0 in exact arithmetic reads, at the
refined double, whatever the rounding of ``ẏ`` leaves on such a row (fuzz ``scaled``
1226004461: 8.99e-10 on every backend, where the 50-digit optimum rounded to double reads
1.6e-11). The refinement has converged there — its correction is below the resolution of
``ẏ`` — so no correction of the whole vector helps; single components do: moving the
component ``j`` whose last place is finest by ``−w_i / J_ij`` cancels row ``i``'s residual to
within that finer rounding.

So, where some row's rounding exceeds ``ROUNDING_HANDOVER`` (the rows where the rounding of
``ẏ`` is visible to the criterion: the kernel hands these to the numpy path too), each row of
such a level left off its target by no more than its own rounding
(:data:`~hqp.numerics.RESIDUAL_ROUNDINGS`) is tried for each component, finest first — a row
of an unmet level is not at the rounding of ``ẏ``: cancelling one at 2.1e12 moved ``ẏ₅`` 4.5e8
units, levels 0–4 lost within their ties and level 5 came out 4.7e-8 relative *below* its
optimum (fuzz ``scaled`` 1242004183 on every solver) — and a candidate is
kept when some level is better and none worse, beyond the refinement's ties
(:func:`hqp.level_order.better_nowhere_worse`, exact residuals), than both the current point and
the refined one (the start, which bounds the drift a tie lets a level make), or better at a
level by a difference the exactness criterion sees, none above worse
(:func:`hqp.level_order.improves`). No level is traded for another below that: judged
lexicographically, a move took level 2 from 5.2e-11 to 0 (both the optimum 0 to the
criterion) and level 5 from 1.2e-12 to 1e-7 (fuzz ``scaled`` 1227003870). At most
``LAST_PLACE_SWEEPS`` sweeps.
"""

from __future__ import annotations

import numpy as np

from .exact import exact_interval_residuals, within_rounding
from .hierarchy import StackedLevel
from .last_place_box import search_box
from .last_place_pairs import search_pairs
from .level_order import improves, level_values
from .numerics import LAST_PLACE_SWEEPS, ROUNDING_HANDOVER


def search_last_places(levels: list[StackedLevel], x: np.ndarray) -> np.ndarray:
    """``x`` or a double next to it that is lexicographically better (module docstring):
    moves of two components (:mod:`hqp.last_place_pairs`) before and after the sweeps of one
    component, which reach farther, then, on small stacks, of every component at once
    (:mod:`hqp.last_place_box`)."""
    if x.size == 0 or not np.all(np.isfinite(x)) or not any(_heavy(lv, x).any() for lv in levels):
        return x
    f_start = np.array(level_values(levels, x))
    current = _sweeps(levels, search_pairs(levels, x, f_start), f_start)
    return search_box(levels, search_pairs(levels, current, f_start), f_start)


def _sweeps(levels: list[StackedLevel], x: np.ndarray, f_start: np.ndarray) -> np.ndarray:
    """At most ``LAST_PLACE_SWEEPS`` sweeps of one-component moves (module docstring)."""
    scale = float(np.linalg.norm(x))
    current, f_current = x, level_values(levels, x)
    for _ in range(LAST_PLACE_SWEEPS):
        moved = False
        for level in levels:
            for i in map(int, np.flatnonzero(_heavy(level, current))):
                w = _residual(level, i, current)
                if not _at_rounding(level, i, current, w):
                    continue
                for j in np.argsort(np.abs(current), kind="stable"):
                    if w == 0.0 or level.J[i, j] == 0.0:
                        continue
                    candidate = current.copy()
                    candidate[j] = current[j] - w / level.J[i, j]
                    if candidate[j] == current[j]:
                        continue
                    f = level_values(levels, candidate)
                    if improves(levels, f, f_current, scale) and (
                        improves(levels, f, f_start, scale)
                    ):
                        current, f_current, moved = candidate, f, True
                        w = _residual(level, i, current)
        if not moved:
            break
    return current


def _heavy(level: StackedLevel, x: np.ndarray) -> np.ndarray:
    """The level's rows whose own rounding (``eps · |J_i|·|ẏ|``) exceeds ROUNDING_HANDOVER."""
    if level.J.size == 0:
        return np.zeros(level.J.shape[0], dtype=bool)
    return np.finfo(float).eps * (np.abs(level.J) @ np.abs(x)) > ROUNDING_HANDOVER


def _residual(level: StackedLevel, i: int, x: np.ndarray) -> float:
    """Row ``i``'s exact residual outside its interval (0 inside)."""
    row = slice(i, i + 1)
    return float(exact_interval_residuals(level.J[row], x, level.lower[row], level.upper[row])[0])


def _at_rounding(level: StackedLevel, i: int, x: np.ndarray, w: float) -> bool:
    """Is row ``i``'s residual ``w`` the rounding of ``ẏ`` (:func:`hqp.exact.within_rounding`,
    against the bound it is outside of)?"""
    bound = level.lower[i] if w < 0 else level.upper[i]
    row = slice(i, i + 1)
    return bool(within_rounding(level.J[row], x, np.array([bound]), np.array([w]))[0])
