"""The kernel driver's packed call (hqp/warm.py, hqp/_kernel.py ``solve_packed``; issue 9j).

* The rows of a hierarchy reach the kernel as the bytes of its tasks' arrays: a task whose
  arrays are not C-contiguous gives the answer of the same task with contiguous copies, bit for
  bit; row data of the wrong size is refused by the kernel, never read past.
* The structure key tells apart hierarchies whose tasks hold the same rows per level in another
  split (equality and inequality rows swapped): each gets the reference's answer.
* ``Solution.level_times`` on the kernel path: one time per level, then the minimum-norm stage,
  measured inside the kernel by the cycle counter (:mod:`hqp._clock`); together less than the
  whole ``solve_time``, which also holds the driver. Computed on first read, kept after pickling.
"""

from __future__ import annotations

import pickle
import time

import numpy as np
import pytest
from hqp.bench.stack_speed import uvms_like_stack

import hqp
from hqp import _clock, warm

SAME_TOL = 1e-9  # kernel vs the numpy reference, relative to 1 + |x|∞ (docs/numerics.md)


def fast(**kw) -> hqp.CascadeQP:
    return hqp.CascadeQP("quadprog", kernel="numba", damping=1e-3, **kw)


def test_the_driver_codes_are_the_kernels():
    from hqp import _kernel

    assert (warm._WARM, warm._USE_MEMO) == (_kernel.WARM, _kernel.USE_MEMO)
    assert (warm._BAD_ROWS, warm._NOT_FINITE) == (_kernel.BAD_ROWS, _kernel.NOT_FINITE)
    assert len({_kernel.OK, _kernel.FALLBACK, _kernel.NOT_FINITE, _kernel.BAD_ROWS}) == 4
    names = warm._STATUS_NAMES
    assert (names[_kernel.CLOSED_FORM], names[_kernel.ACTIVE_SET], names[_kernel.LOCKED]) == (
        "closed-form", "active-set", "locked")  # fmt: skip


def _strided(levels):
    """The same hierarchy, every task's J a column slice of a wider matrix and its bounds
    every other entry of a longer vector (not C-contiguous)."""
    out = []
    for level in levels:
        tasks = []
        for t in level:
            wide = np.zeros((t.J.shape[0], 2 * t.J.shape[1]))
            wide[:, ::2] = t.J
            J = wide[:, ::2]
            lo, up = np.repeat(t.lower, 2)[::2], np.repeat(t.upper, 2)[::2]
            if isinstance(t, hqp.Equality):
                tasks.append(hqp.Equality.trusted(J, lo, name=t.name))
            else:
                tasks.append(hqp.Inequality.trusted(J, lo, up, name=t.name))
        out.append(tasks)
    return out


def test_tasks_with_strided_arrays_give_the_contiguous_answer_bit_for_bit():
    a, b = fast(), fast()
    for seed in range(4):
        levels = uvms_like_stack(seed)
        strided = _strided(levels)
        assert not strided[0][0].J.flags.c_contiguous
        sa, sb = a.solve(levels), b.solve(strided)
        assert sa.extras["kernel"] == sb.extras["kernel"] == "numba"
        assert np.array_equal(sa.x, sb.x)


def test_row_data_of_another_size_is_refused_by_the_kernel():
    from hqp import _kernel

    solver = fast()
    levels = uvms_like_stack(0)
    solver.solve(levels)
    ((key, st),) = solver._fast._structures.items()
    out = np.empty(st.out_size)
    M, n = int(st.ib[0]), int(st.ib[1])
    for rows in (M * n + 2 * M - 1, M * n + 2 * M + 1, 0):
        code = _kernel.solve_packed(np.zeros(rows).tobytes(), st.fb, st.ib, st.sb, out, 0)
        assert code == _kernel.BAD_ROWS


def test_the_same_rows_split_otherwise_between_equality_and_inequality_is_another_structure():
    rng = np.random.default_rng(3)
    J1, J2, J3 = rng.normal(size=(2, 5)), rng.normal(size=(3, 5)), rng.normal(size=(4, 5))
    first = [
        [hqp.Equality(J1, rng.normal(size=2)), hqp.Inequality(J2, upper=-np.ones(3))],
        [hqp.Equality(J3, rng.normal(size=4))],
    ]
    second = [  # 3 equality rows then 2 inequality rows: the same rows per level
        [hqp.Equality(J2, rng.normal(size=3)), hqp.Inequality(J1, upper=-np.ones(2))],
        [hqp.Equality(J3, rng.normal(size=4))],
    ]
    solver, ref = fast(), hqp.CascadeQP("quadprog", damping=1e-3)
    for levels in (first, second, first, tuple(second)):
        got, want = solver.solve(levels), ref.solve(levels)
        assert got.extras["kernel"] == "numba"
        assert np.abs(got.x - want.x).max() <= SAME_TOL * (1.0 + np.abs(want.x).max())
    assert len(solver._fast._structures) == 2


@pytest.mark.skipif(not _clock.COUNTER, reason="no cycle counter read on this architecture")
def test_kernel_level_times_are_per_level_and_inside_the_solve_time():
    solver = fast()
    for seed in range(3):
        levels = uvms_like_stack(seed, levels=7)
        sol = solver.solve(levels)
        assert sol.extras["kernel"] == "numba"
        times = sol.level_times
        assert len(times) == len(levels) + 1  # then the minimum-norm stage
        assert all(t > 0.0 for t in times)
        assert sum(times) < sol.solve_time
        assert sol.level_times is times  # computed once, then kept
        again = pickle.loads(pickle.dumps(sol))
        assert again.level_times == times


@pytest.mark.skipif(not _clock.COUNTER, reason="no cycle counter read on this architecture")
def test_the_cycle_counter_in_seconds_measures_what_perf_counter_measures():
    per_tick = _clock.seconds_per_tick()
    assert per_tick is not None and per_tick > 0.0
    t0, c0 = time.perf_counter(), _clock.read_counter()
    time.sleep(0.05)
    c1, t1 = _clock.read_counter(), time.perf_counter()
    assert (c1 - c0) * per_tick == pytest.approx(t1 - t0, rel=0.05)


def test_a_fallback_solve_keeps_the_references_level_times():
    solver = fast()
    levels = uvms_like_stack(1)
    solver._fast._solve = _raises  # the kernel fails: the reference answers
    sol = solver.solve(levels)
    assert sol.extras["kernel"] == "fallback"
    assert len(sol.level_times) == len(levels)  # the reference times its levels


def _raises(*args):
    raise FloatingPointError("a kernel that fails")
