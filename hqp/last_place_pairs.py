"""The last places of the answer, two components at a time.

One component ``j`` moves every row ``i`` by ``J_ij · u_j`` per unit in its last place
(``u_j = spacing(ẏ_j)``): it puts one heavy row on its target to within that, and moves every
other heavy row with it. Two components together reach the integer combinations
``m_j · u_j · J_:j + m_k · u_k · J_:k``, a lattice fine enough to meet one row while keeping
another: fuzz ``scaled`` 1230003776 (rows of norm 2.6e6 and 3.4e5 at ‖ẏ‖ = 1.1e7) has its
level 7 at 8.6e-9 after the one-component search and 5.7e-9 at the 50-digit optimum rounded to
double (optimum 1e-75), and meets every level one unit from ``ẏ₁`` and four from ``ẏ₅``
away; ``scaled`` 1233004393 and 2213006724 alike (at levels 7 and 5).

Every move ``|m_j|, |m_k| ≤ PAIR_MOVE_UNITS`` over every pair of nonzero components is
predicted at once from the exact residuals at ``ẏ`` (linear: ``J (ẏ + D m) − t = (J ẏ − t) +
J D m``, in the doubles of ``ẏ``'s binades); those that improve on both the current point and
the start (:func:`hqp.level_order.improves`) are ranked lexicographically at the resolution
of the exactness criterion (a level within it of the best decides nothing), smallest move
first, and the first whose exact level values confirm it is kept. At most
``PAIR_MOVE_ROUNDS`` rounds, each from the point the last one kept.
"""

from __future__ import annotations

import numpy as np

from .exact import exact_residuals
from .hierarchy import StackedLevel
from .level_order import bands, improves, level_values, tie
from .numerics import (
    EXACT_ATOL,
    EXACT_RTOL,
    PAIR_MOVE_CHECKS,
    PAIR_MOVE_ROUNDS,
    PAIR_MOVE_UNITS,
)


def search_pairs(levels: list[StackedLevel], x: np.ndarray, f_start: np.ndarray) -> np.ndarray:
    """``x`` or a double within ``PAIR_MOVE_UNITS`` units of it in two components that
    improves on ``x`` and on the start's level values ``f_start`` (module docstring)."""
    scale = float(np.linalg.norm(x))
    for _ in range(PAIR_MOVE_ROUNDS):
        moved = _one_round(Moves(levels, x, scale), f_start)
        if moved is x:
            break
        x = moved
    return x


def _one_round(moves: Moves, f_start: np.ndarray) -> np.ndarray:
    levels, x, f_x, scale = moves.levels, moves.x, moves.f_x, moves.scale
    found, predicted = moves.improving(f_start)
    for index in ranked(predicted, np.abs(found[:, 2:]).sum(axis=1))[:PAIR_MOVE_CHECKS]:
        candidate = x + moves.dense(found[index]) * np.spacing(np.abs(x))
        f = level_values(levels, candidate)
        if improves(levels, f, f_x, scale) and improves(levels, f, f_start, scale):
            return candidate
    return x


class Moves:
    """The moves of two components from ``x`` (and, for :mod:`hqp.last_place_box`, of every
    component) and their level values predicted from the exact residuals at ``x``, over the
    levels they can change: those whose ``‖w_k‖²`` the largest
    move (``2 · PAIR_MOVE_UNITS`` units of the row's largest column) can change by more than
    a tie (:func:`hqp.level_order.tie`), the others staying at their value at ``x``."""

    def __init__(self, levels: list[StackedLevel], x: np.ndarray, scale: float):
        self.levels, self.x, self.scale = levels, x, scale
        self.f_x = np.array(level_values(levels, x))
        J = np.vstack([level.J for level in levels])
        self.lo = np.concatenate([level.lower for level in levels])
        self.up = np.concatenate([level.upper for level in levels])
        self.below = exact_residuals(J, x, np.where(np.isfinite(self.lo), self.lo, 0.0))
        self.above = exact_residuals(J, x, np.where(np.isfinite(self.up), self.up, 0.0))
        self.per_unit = J * np.spacing(np.abs(x))
        of_level = np.repeat(np.arange(len(levels)), [level.J.shape[0] for level in levels])
        reach = 2 * PAIR_MOVE_UNITS * np.max(np.abs(self.per_unit), axis=1, initial=0.0)
        w = self._residuals(np.zeros((1, J.shape[0])))[0]
        change = np.bincount(of_level, 2 * np.abs(w) * reach + reach**2, len(levels))
        tied = change <= tie(bands(levels, scale), np.maximum(self.f_x - change, 0), self.f_x)
        self.changing = np.flatnonzero(~tied)
        self.rows = np.flatnonzero(np.isin(of_level, self.changing))
        self.indicator = of_level[self.rows, None] == self.changing[None, :]

    def _residuals(self, shift: np.ndarray, rows=slice(None)) -> np.ndarray:
        lo, up = self.lo[rows], self.up[rows]
        w = np.where(np.isfinite(lo), np.minimum(self.below[rows] + shift, 0.0), 0.0)
        return w + np.where(np.isfinite(up), np.maximum(self.above[rows] + shift, 0.0), 0.0)

    def residuals_after(self, shift: np.ndarray) -> np.ndarray:
        """The changing levels' rows' exact residuals after moves that shift their values by
        ``shift`` (moves × those rows)."""
        return self._residuals(shift, self.rows)

    def improving(self, f_start: np.ndarray):
        """The moves ``(j, k, m_j, m_k)`` predicted to improve on ``x`` and on ``f_start``,
        and their predicted level values."""
        if self.changing.size == 0:
            return np.zeros((0, 4)), np.zeros((0, len(self.levels)))
        units = np.arange(-PAIR_MOVE_UNITS, PAIR_MOVE_UNITS + 1, dtype=float)
        a, b = (grid.ravel() for grid in np.meshgrid(units, units, indexing="ij"))
        P = self.per_unit[self.rows].T  # components × rows
        found, values = [], []
        components = np.flatnonzero(self.x)
        for p, j in enumerate(components[:-1]):
            ks = components[p + 1 :]  # every pair (j, k > j) at once: shifts ks × units × rows
            shift = a[None, :, None] * P[j] + b[None, :, None] * P[ks][:, None, :]
            w = self._residuals(shift, self.rows).reshape(-1, self.rows.size)
            f = np.tile(self.f_x, (w.shape[0], 1))
            f[:, self.changing] = (w * w) @ self.indicator
            keep = improves(self.levels, f, self.f_x, self.scale)
            keep &= improves(self.levels, f, f_start, self.scale)
            if keep.any():
                pairs = np.column_stack([np.full(ks.size * a.size, j), np.repeat(ks, a.size)])
                units = np.column_stack([np.tile(a, ks.size), np.tile(b, ks.size)])
                found.append(np.column_stack([pairs, units])[keep])
                values.append(f[keep])
        if not found:
            return np.zeros((0, 4)), np.zeros((0, len(self.levels)))
        return np.vstack(found), np.vstack(values)

    def dense(self, move: np.ndarray) -> np.ndarray:
        """The move ``(j, k, m_j, m_k)`` as units per component."""
        units = np.zeros(self.x.size)
        units[int(move[0])], units[int(move[1])] = move[2], move[3]
        return units


def ranked(predicted: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """The candidates' order: lexicographic with each level's values within the exactness
    criterion of the best as equal, then the smallest move (``sizes``: its units, summed)."""
    remaining = np.arange(predicted.shape[0])
    for k in range(predicted.shape[1]):
        if remaining.size <= 1:
            break
        column = predicted[remaining, k]
        best = column.min()
        remaining = remaining[column <= best + EXACT_ATOL + EXACT_RTOL * best]
    return remaining[np.argsort(sizes[remaining], kind="stable")]
