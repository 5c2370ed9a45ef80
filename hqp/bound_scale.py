"""Hierarchies whose bounds approach the range of doubles, solved at a power-of-two scale.

The lexicographic optimum is positively homogeneous in the bounds: scaling every ``lower``,
``upper`` and target by ``α > 0`` scales every level's residuals, the optimum ``ẏ`` and its
slacks by ``α`` (each level is a least squares ``min ‖dist(J ẏ, [αl, αu])‖``, the damping and
minimum-norm terms are quadratic in ``ẏ`` too), and every decision of the solver is relative
to the rows and to ``‖ẏ‖`` (docs/numerics.md §1). With ``α`` a power of two the scaling is
exact. So when a hierarchy's largest finite bound exceeds :data:`BOUND_RESCALE_LIMIT` (read
before the numpy path solves, and on the kernel's answer when it is not finite or beyond
the limit), it is solved again with its bounds brought into ``[0.5, 1)`` and
the answer scaled back (:meth:`hqp.CascadeQP.solve`): its optimum may be
representable (‖ẏ‖ ~ 1e280 on the runaway mission q10-large with ``cascade-exact``, rows of
norm 1) while the squares the solve forms are not (``inf`` components came back, silently).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .solution import Solution
from .tasks import Equality, Inequality

#: Largest finite bound solved as it is: 2^256 ≈ 1.2e77, so that the squares of ``ẏ``
#: (past 1.3e154 they overflow) keep 1e77 of room for the conditioning of the rows.
BOUND_RESCALE_LIMIT = 2.0**256


def bound_scale(levels: Sequence[Sequence]) -> float:
    """The power of two that brings the largest finite bound into ``[0.5, 1)``, or 1.0 when
    it is within :data:`BOUND_RESCALE_LIMIT` (or the levels are not tasks: validation then
    says what is wrong)."""
    sides = []
    for level in levels:
        for task in level if isinstance(level, (list, tuple)) else ():
            if not isinstance(task, (Equality, Inequality)):
                return 1.0
            sides += [task.lower, task.upper]
    return _power_of_two_below(_largest_finite(sides))


def stacked_bound_scale(stacked: Sequence) -> float:
    """:func:`bound_scale` of levels already stacked (:class:`hqp.hierarchy.StackedLevel`), so
    that the numpy path can read it before it solves (its refinement's exact residuals of such
    an answer overflow; scipy then refused them)."""
    return _power_of_two_below(
        _largest_finite([side for lv in stacked for side in (lv.lower, lv.upper)])
    )


def _largest_finite(sides: list[np.ndarray]) -> float:
    """The largest finite ``|bound|`` of ``sides`` (0 if none), in one pass over them all."""
    bounds = np.abs(np.concatenate(sides)) if sides else np.zeros(0)
    finite = bounds[bounds < np.inf]
    return float(finite.max()) if finite.size else 0.0


def _power_of_two_below(largest: float) -> float:
    """The power of two that brings ``largest`` into ``[0.5, 1)``, or 1.0 within the limit."""
    if not largest > BOUND_RESCALE_LIMIT:
        return 1.0
    return math.ldexp(1.0, -math.frexp(largest)[1])


def scaled(levels: Sequence[Sequence], factor: float) -> list[list]:
    """``levels`` with every bound, target and iCAT reference times ``factor``."""
    return [[_scaled_task(task, factor) for task in level] for level in levels]


def unscaled(solution: Solution, factor: float) -> Solution:
    """The solution of the scaled hierarchy brought back (``ẏ`` and slacks over ``factor``),
    the scale named in ``extras["bounds_scaled_by"]``."""
    return Solution(
        x=solution.x / factor,
        slacks=[w / factor for w in solution.slacks],
        status=list(solution.status),
        backend=solution.backend,
        solve_time=solution.solve_time,
        qp_calls=solution.qp_calls,
        fallbacks=dict(solution.fallbacks),
        dropped=dict(solution.dropped),
        level_times=list(solution.level_times),
        active_sets=list(solution.active_sets),
        extras={**solution.extras, "bounds_scaled_by": factor},
    )


def _scaled_task(task, factor: float):
    common = {"name": task.name, "activation": task.activation, "icat": task.icat}
    if isinstance(task, Equality):
        return Equality(task.J, task.target * factor, **common)
    return Inequality(
        task.J,
        task.lower * factor,
        task.upper * factor,
        reference=task.reference * factor,
        **common,
    )
