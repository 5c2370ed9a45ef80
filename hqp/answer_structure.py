"""The cascade's answer read as a lexicographic equality problem (docs/numerics.md §2 step 10).

Every inequality row the answer holds at a bound (within round-off) and, per level, the
least-squares rows (equality rows and rows left with a slack, at their target): the structure
the refinement (:mod:`hqp.refine`) solves once more with exact residuals, and the polish
(:mod:`hqp.free_gradient`) steps on.
"""

from __future__ import annotations

import numpy as np

from .exact import exact_interval_residuals, outside_beyond_rounding
from .hierarchy import StackedLevel
from .lsi import row_norms
from .numerics import CascadeNumerics
from .tasks import interval_residual


class AnswerStructure:
    """The cascade's answer read as a lexicographic equality problem (every level's rows
    classified at once, then split by level)."""

    def __init__(self, levels: list[StackedLevel], x, num: CascadeNumerics, outside_as_slack=False):
        J = np.vstack([level.J for level in levels])
        lo = np.concatenate([level.lower for level in levels])
        up = np.concatenate([level.upper for level in levels])
        is_eq = np.concatenate([level.is_equality for level in levels])
        cuts = np.cumsum([level.J.shape[0] for level in levels])[:-1]
        scale = float(np.linalg.norm(x))
        norms = row_norms(J)
        use = norms > 0
        eq = (is_eq | (lo == up)) & use
        ineq = ~eq & use & (np.isfinite(lo) | np.isfinite(up))
        y = J @ x
        w = interval_residual(y, lo, up) / np.where(use, norms, 1.0)
        slack = ineq & (np.abs(w) > num.active_tol * scale)
        if outside_as_slack:  # rows outside beyond their own rounding eps·|J_i|·|ẏ| (exact)
            w_x = exact_interval_residuals(J, x, lo, up)
            slack |= ineq & outside_beyond_rounding(J, x, w_x)
            w = np.where(w_x != 0, w_x, w)  # the side of their target: exact (only its sign)
        near = num.feasibility_tol * scale * norms
        with np.errstate(invalid="ignore"):
            at_lo = ineq & ~slack & (np.abs(y - lo) <= near)
            at_up = ineq & ~slack & (np.abs(y - up) <= near)
            # An interval narrower than ``near`` is within it of both bounds: the row is held
            # at the nearer one, as hqp.active_set.active_rows. At its lower bound whatever the
            # answer, a row of norm 1e6 with an interval 1.9e-6 wide (unit) that the cascade
            # had put at its upper bound, the 50-digit optimum's, was moved across the interval
            # by the correction (fuzz ``scaled`` 2213006791).
            at_up &= ~at_lo | (np.abs(y - up) < np.abs(y - lo))
            at_lo &= ~at_up
        target = np.where(eq, lo, np.where(w < 0, lo, up))
        ls = eq | slack
        self._ls, self._target = ls, target
        self.ls = [
            (Jk[k], tk[k], nk[k])
            for Jk, tk, nk, k in zip(
                np.split(J, cuts), np.split(target, cuts), np.split(norms, cuts),
                np.split(ls, cuts), strict=True,
            )
        ]  # fmt: skip
        met = ineq & ~slack  # held or free: rows the answer meets
        self.met = (J[met], lo[met], up[met])
        self._rows = (J, lo, up, norms)
        self._met_index = np.flatnonzero(met)
        self._bound = np.where(at_lo, lo, up)
        self._held = at_lo | at_up
        self._set_held()

    def _set_held(self) -> None:
        # Held rows keep their own entries: the residual is that of the row as given (its unit
        # version, rounded, is another row; at σ = 1e-9 that moved a level by 1e-8).
        J, _, _, norms = self._rows
        held = self._held
        self.H, self.h, self.h_norm = J[held], self._bound[held], norms[held]

    def hold(self, k: int, at_upper: bool, inward: float = 0.0) -> None:
        """Hold met row ``k`` (index into ``met``) at its upper or lower bound (moved ``inward``,
        in the row's own units)."""
        i = self._met_index[k]
        _, lo, up, _ = self._rows
        self._bound[i] = up[i] - inward if at_upper else lo[i] + inward
        self._held[i] = True
        self._set_held()

    def same_reading(self, other: AnswerStructure) -> bool:
        """Are the same rows held at the same bounds, and the same rows least-squares rows
        with the same targets?"""
        held, ls = self._held, self._ls
        return bool(
            np.array_equal(held, other._held)
            and np.array_equal(self._bound[held], other._bound[held])
            and np.array_equal(ls, other._ls)
            and np.array_equal(self._target[ls], other._target[ls])
        )

    def slack_only_here(self, other: AnswerStructure) -> np.ndarray:
        """Rows (all levels stacked) this reading takes as least-squares rows and ``other``
        does not: where two readings of one answer differ in their structure."""
        return self._ls & ~other._ls

    def is_held(self, k: int) -> bool:
        return bool(self._held[self._met_index[k]])
