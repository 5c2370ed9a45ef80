"""The last places of the answer, every component at once, on small stacks.

The moves of one and two components (:mod:`hqp.last_place`, :mod:`hqp.last_place_pairs`)
reach the lattice ``Σ m_j · u_j · J_:j`` along its axes and planes only. Where a level needs
more of them at once (a closest-vector problem on the grid of doubles) they stop short: fuzz
``scaled`` 1239004310 (4 variables, ‖ẏ‖ = 1.9e7, level 0's rows up to 7.2e5, its optimum 0)
reads 1.0e-9 at level 0 after them, 10× the criterion, where the move (5, −3, 6, −5) units
reads 4.3e-11 and meets every level.

On a stack of at most ``BOX_MOVE_VARIABLES`` variables every move in the box
``|m_j| ≤ K`` is predicted at once, ``K`` the largest for which the box holds at most
``BOX_MOVE_BUDGET`` moves (and at most ``PAIR_MOVE_UNITS``), and judged as the moves of two
(:class:`hqp.last_place_pairs.Moves`: linear from the exact residuals at ``ẏ``, kept where
:func:`hqp.level_order.improves` holds on the current point and on the start, ranked, the
first ``PAIR_MOVE_CHECKS`` confirmed with exact level values).
"""

from __future__ import annotations

import numpy as np

from .hierarchy import StackedLevel
from .last_place_pairs import Moves, ranked
from .level_order import improves, level_values
from .numerics import BOX_MOVE_BUDGET, BOX_MOVE_VARIABLES, PAIR_MOVE_CHECKS, PAIR_MOVE_UNITS


def box_units(n: int) -> int:
    """``K`` of the box ``|m_j| ≤ K`` searched on ``n`` variables (0: none)."""
    if n == 0 or n > BOX_MOVE_VARIABLES:
        return 0
    k = int(np.floor((BOX_MOVE_BUDGET ** (1.0 / n) - 1) / 2))
    return min(k, PAIR_MOVE_UNITS)


def search_box(levels: list[StackedLevel], x: np.ndarray, f_start: np.ndarray) -> np.ndarray:
    """``x`` or a double in the box of :func:`box_units` around it that improves on ``x``
    and on the start's level values ``f_start`` (module docstring)."""
    k = box_units(x.size)
    if k == 0:
        return x
    scale = float(np.linalg.norm(x))
    moves = Moves(levels, x, scale)
    if moves.changing.size == 0:
        return x
    # every move of the box, the last component fastest (as itertools.product)
    units = np.indices((2 * k + 1,) * x.size).reshape(x.size, -1).T.astype(float) - k
    w = moves.residuals_after(units @ moves.per_unit[moves.rows].T)
    f = np.tile(moves.f_x, (units.shape[0], 1))
    f[:, moves.changing] = (w * w) @ moves.indicator
    keep = improves(levels, f, moves.f_x, scale) & improves(levels, f, f_start, scale)
    if not keep.any():
        return x
    units, f = units[keep], f[keep]
    for index in ranked(f, np.abs(units).sum(axis=1))[:PAIR_MOVE_CHECKS]:
        candidate = x + units[index] * np.spacing(np.abs(x))
        exact = level_values(levels, candidate)
        if improves(levels, exact, moves.f_x, scale) and improves(levels, exact, f_start, scale):
            return candidate
    return x
