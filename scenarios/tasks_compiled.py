"""Compiled row evaluation of :class:`hqp.scenarios.tasks_arm.JointLimits` (docs/performance.md);
module-level so that numba's on-disk cache can keep it.

The joint-limit task has one row per joint, each with its own two bells, bounds, reference and
activation: written in Python floats it is ~25 operations and two ``math.cos`` per joint
(~15 µs for seven joints, all interpreter overhead), in numpy ~20 calls on 7-entry arrays. One
compiled call does the same arithmetic, operation by operation, in machine code (~1 µs).

The same operations in the same order, so the same numbers: IEEE-754 ``+ − × /`` are exactly
rounded in both, numba compiles without fast-math (no reassociation, no fused multiply-add) and
``math.cos`` compiles to a call of the C library's ``cos``, the function Python's ``math.cos``
calls. ``joint_limit_rows.py_func`` is the uncompiled function (Python floats), the reference
tests/test_tasks_compiled.py checks the compiled one against, bit for bit.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def joint_limit_rows(q, limits, gain, relax, phase, band_eps, out):  # pragma: no cover
    """Fill ``out`` (4 × n: lower, upper, reference ẋ, activation per joint) and return the
    smallest joint margin ``min_i min(q_i − jlmin_i, jlmax_i − q_i)`` (rad).

    ``limits`` (5 × n) holds per joint ``jlmin, jlmax, jlmin + δ, jlmax − δ, mid`` (rad). Per
    joint (docs/tasks.md): ``A_lo = Dec(jlmin, jlmin + δ, 0, 1, q)``, ``A_hi = Inc(jlmax − δ,
    jlmax, 0, 1, q)`` written out as :mod:`hqp.bells` does them, ``ẋ = gain(mid − q)``, the
    lower bound ``ẋ − relax(1 − A_lo)/A_lo`` (``−inf`` for ``A_lo ≤ band_eps``), the upper
    ``ẋ + relax(1 − A_hi)/A_hi`` (``+inf`` for ``A_hi ≤ band_eps``) — :func:`banded_bound` — and
    the activation ``clip((A_lo + A_hi)·phase, 0, 1)``.
    """
    margin = math.inf
    for i in range(q.size):
        qi = q[i]
        lo, hi, lo_band, hi_band, mid = (
            limits[0, i], limits[1, i], limits[2, i], limits[3, i], limits[4, i]
        )  # fmt: skip
        s_lo = min(max((qi - lo) / (lo_band - lo), 0.0), 1.0)
        a_lo = 0.5 * math.cos(math.pi * s_lo) + 0.5
        s_hi = min(max((qi - hi_band) / (hi - hi_band), 0.0), 1.0)
        a_hi = 0.5 * math.cos(math.pi * s_hi + math.pi) + 0.5
        x = gain * (mid - qi)
        out[0, i] = x - relax * (1.0 - a_lo) / a_lo if a_lo > band_eps else -math.inf
        out[1, i] = x + relax * (1.0 - a_hi) / a_hi if a_hi > band_eps else math.inf
        out[2, i] = x
        out[3, i] = min(max((a_lo + a_hi) * phase, 0.0), 1.0)
        margin = min(margin, qi - lo, hi - qi)
    return margin
