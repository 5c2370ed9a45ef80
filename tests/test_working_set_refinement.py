"""The working-set minimiser of a level QP is refined with exact residuals (hqp/lsi.py).

A level's inequality rows of norm 1.5e-5 left 1.16 short have slacks of 7.8e4 (unit rows):
the minimum-norm point of the working rows then carries round-off of 1e-11 into the step
along the level's own directions, which the objective corrects only to 5e-12 along a
direction one light row sees. Fuzz ``scaled`` 1242003769 (two variables, eight levels): level
0 kept a row of norm 1.6e3 at its bound where the optimum leaves it 1.6e-8 outside, and every
lower level came out 2.1e-8 relative high on every backend.
"""

from __future__ import annotations

import warnings

import fuzz_cases as F
import mpmath
import numpy as np
import pytest

import hqp
import hqp.active_set
import hqp.cascade_run
from hqp import active_set
from hqp.lsi import minimiser_on, refined_minimiser

SEED = 1242003769
NUM = hqp.CascadeQP("quadprog").numerics


def _level_zero_problem():
    """The case's level-0 QP as the cascade poses it (every inequality row at its lower bound
    at the optimum: the working set is all of them)."""
    caught = []
    pose = hqp.cascade_run.solve_level_qp

    def spy(p, v0, solver, level):
        caught.append(p)
        return pose(p, v0, solver, level)

    with pytest.MonkeyPatch.context() as mp, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mp.setattr(hqp.cascade_run, "solve_level_qp", spy)
        hqp.CascadeQP("quadprog").solve(F.to_hqp(F.case("scaled", SEED)))
    return caught[0]


def _minimiser_in_50_digits(p, W, beta) -> np.ndarray:
    """The KKT system of ``min ½‖E v − f‖²`` on ``M_W v = beta``, solved in 50 digits."""
    n, m = p.E.shape[1], W.size
    with mpmath.workdps(50):
        E, MW = mpmath.matrix(p.E.tolist()), mpmath.matrix(p.M[W].tolist())
        H, g = E.T * E, E.T * mpmath.matrix(p.f.tolist())
        K, rhs = mpmath.zeros(n + m, n + m), mpmath.zeros(n + m, 1)
        for i in range(n):
            rhs[i] = g[i]
            for j in range(n):
                K[i, j] = H[i, j]
        for i in range(m):
            rhs[n + i] = mpmath.mpf(float(beta[i]))
            for j in range(n):
                K[n + i, j] = K[j, n + i] = MW[i, j]
        solution = mpmath.lu_solve(K, rhs)
        return np.array([float(solution[i]) for i in range(n)])


def test_the_refined_working_set_minimiser_is_the_50_digit_one_rounded():
    p = _level_zero_problem()
    W = np.arange(p.M.shape[0])
    beta = p.lo.copy()
    assert np.all(np.isfinite(beta)) and np.abs(beta).max() > 1e4  # rows far from the origin
    exact = _minimiser_in_50_digits(p, W, beta)
    plain = minimiser_on(p, W, beta, np.zeros(p.E.shape[1]), NUM)
    refined = refined_minimiser(p, W, beta, plain, NUM)
    # The slack of the row of norm 1.6e3 (component 3, -9.5e-12) decides every lower level.
    assert abs(refined[3] - exact[3]) <= 1e-12 * abs(exact[3])
    assert np.all(np.abs(refined - exact) <= 4 * np.spacing(np.abs(exact)))
    assert active_set.certify(p, refined, NUM, NUM.active_tol)
    # The criterion can fail: the minimiser without the refinement is 31 % off in that slack
    # and its certificate fails.
    assert abs(plain[3] - exact[3]) > 0.1 * abs(exact[3])
    assert not active_set.certify(p, plain, NUM, NUM.active_tol)


# (seed, a backend that misses a level without the refinement, that level): 1234003790's
# level 0 holds a row of norm 100 at its bound where the optimum leaves it 8.5e-11 outside.
CASES = [(SEED, "quadprog", 1), (1234003790, "osqp", 2)]


@pytest.mark.filterwarnings("ignore")
@pytest.mark.parametrize("seed, backend, level", CASES)
def test_a_level_whose_rows_are_far_from_the_origin_is_exact_on_every_backend(
    seed, backend, level, monkeypatch
):
    from test_narrow_intervals import solved_scaled

    lexmp, bounds, tasks, answers, exact = solved_scaled(seed, kernel=True)
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b
    # The criterion can fail: without the refinement a level is missed.
    monkeypatch.setattr(hqp.active_set, "refined_minimiser", lambda p, W, beta, t, num: t)
    x = hqp.CascadeQP(backend).solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == level
