"""What the kernel driver keeps between solves (hqp/warm.py, hqp/_closed_form.py; issue 9 item 2).

* A level's closed-form factorization is reused when its rows and the nullspace it enters with
  are bit-identical to the solve that built it: the answer must be the cold solve's (the factor /
  apply split repeats the same operations, so equal bit for bit; held to 1e-12 here).
* A level whose rows changed, or that enters with another nullspace, is refactorized.
* The structure cache skips re-validation only for hierarchies whose task classes and shapes it
  has validated: bad input still gets its :class:`hqp.HqpError`.
"""

from __future__ import annotations

import numpy as np
import pytest

import hqp

N = 13
REUSE_TOL = 1e-12  # reused answer vs cold, relative to 1 + |x|∞


def fast(**kw) -> hqp.CascadeQP:
    return hqp.CascadeQP("quadprog", kernel="numba", damping=1e-3, **kw)


def coordination_levels(step: int, top_rows: np.ndarray | None = None):
    """A two-solve step's second hierarchy: a constant top ``[I₆ 0] ẏ = v`` (v drifts), a
    drifting inequality and a drifting equality below it."""
    rng = np.random.default_rng(step)
    top = np.hstack([np.eye(6), np.zeros((6, N - 6))]) if top_rows is None else top_rows
    v = 0.1 * np.sin(0.3 * step + np.arange(6))
    ineq = rng.normal(size=(2, N))
    eq = rng.normal(size=(4, N))
    return [
        [hqp.Equality(top, v, name="coordination")],
        [hqp.Inequality(ineq, upper=[0.05, 0.05], name="limit")],
        [hqp.Equality(eq, rng.normal(size=4), name="goal")],
    ]


def reused(solver: hqp.CascadeQP) -> int:
    return solver._fast.memo_reuses()


def assert_same(a, b):
    scale = 1.0 + np.abs(b.x).max()
    assert np.abs(a.x - b.x).max() <= REUSE_TOL * scale
    for wa, wb in zip(a.slacks, b.slacks, strict=True):
        assert np.abs(wa - wb).max(initial=0.0) <= REUSE_TOL * scale


def test_a_constant_top_level_reuses_its_factorization_and_gives_the_cold_answer():
    solver, cold = fast(), fast(warm_start=False)
    for step in range(12):
        levels = coordination_levels(step)
        a, b = solver.solve(levels), cold.solve(levels)
        assert a.extras["kernel"] == b.extras["kernel"] == "numba"
        assert_same(a, b)
    assert reused(solver) == 11  # the top level, every step after the first
    assert reused(cold) == 0


def test_a_reused_factorization_gives_the_recomputed_answer_bit_for_bit():
    """Equality levels only (no active set, whose warm path may differ by round-off): the
    factor / apply split repeats the cold operations exactly."""
    solver, cold = fast(), fast(warm_start=False)
    for step in range(6):
        top, _, goal = coordination_levels(step)
        a, b = solver.solve([top, goal]), cold.solve([top, goal])
        assert np.array_equal(a.x, b.x), step
    assert reused(solver) == 5


def test_a_changed_top_level_is_not_reused():
    solver, cold = fast(), fast(warm_start=False)
    base = np.hstack([np.eye(6), np.zeros((6, N - 6))])
    for step in range(6):
        top = base.copy()
        top[0, 6] = 1e-3 * (step + 1)  # the rows change at every step, by a little
        levels = coordination_levels(step, top)
        a, b = solver.solve(levels), cold.solve(levels)
        assert_same(a, b)
    assert reused(solver) == 0


def test_the_same_rows_entering_another_nullspace_are_refactorized():
    """Level 2's rows are constant, level 1's change: the nullspace level 2 enters with differs
    at every step, so its kept factors must not be used."""
    rng = np.random.default_rng(5)
    second = rng.normal(size=(3, N))
    solver, cold = fast(), fast(warm_start=False)
    for _ in range(6):
        first = rng.normal(size=(2, N))
        levels = [[hqp.Equality(first, [0.1, -0.2])], [hqp.Equality(second, [0.3, 0.0, 0.1])]]
        a, b = solver.solve(levels), cold.solve(levels)
        assert_same(a, b)
    assert reused(solver) == 0
    same = [[hqp.Equality(first, [0.1, -0.2])], [hqp.Equality(second, [0.0, 0.2, 0.1])]]
    assert_same(solver.solve(same), cold.solve(same))
    assert reused(solver) == 2  # now both levels meet the rows (and nullspace) they were built on


def test_a_reused_rank_deficient_level_reports_the_same_dropped_directions():
    a = np.array([1.0, 0.0, 0.0])
    b = np.array([0.0, 1.0, 0.0])
    rows = np.vstack([np.array([0.0, 0.0, 1.0]), a + 1e-11 * b])
    solver = fast()
    answers = []
    for step in range(3):
        levels = [[hqp.Equality(a[None], [1.0])], [hqp.Equality(rows, [0.5, 2.0 + step])]]
        answers.append((solver.solve(levels), fast(warm_start=False).solve(levels)))
    assert reused(solver) >= 2
    for warm, cold in answers:
        assert warm.dropped == cold.dropped == {1: 1}
        assert_same(warm, cold)


def test_bad_input_still_raises_after_its_structure_was_cached():
    solver = fast()
    good = coordination_levels(0)
    solver.solve(good)
    task = good[1][0]
    with pytest.raises(hqp.ConfigurationError):
        solver.solve([good[0], task, good[2]])  # a level that is a task, not a list
    with pytest.raises(hqp.ConfigurationError):
        solver.solve([good[0], [object()], good[2]])
    with pytest.raises(hqp.ShapeError):
        solver.solve([good[0], [hqp.Inequality(np.ones((2, N + 1)), upper=1.0)], good[2]])
    with pytest.raises(hqp.ConfigurationError):
        solver.solve([])
    with pytest.raises(hqp.ConfigurationError):
        solver.solve(iter(good))  # not a sequence
    # other sequence types are answered too, as on the reference path
    np.testing.assert_array_equal(solver.solve(tuple(good)).x, solver.solve(good).x)


def test_old_solutions_keep_their_values_after_later_solves():
    """The row buffers are reused in place; a Solution's arrays must not alias them."""
    solver = fast()
    first = solver.solve(coordination_levels(0))
    kept = (first.x.copy(), [w.copy() for w in first.slacks])
    for step in range(1, 4):
        solver.solve(coordination_levels(step))
    np.testing.assert_array_equal(first.x, kept[0])
    for w, k in zip(first.slacks, kept[1], strict=True):
        np.testing.assert_array_equal(w, k)
