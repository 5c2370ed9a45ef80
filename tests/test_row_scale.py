"""A row's feasibility is judged against the round-off of its own terms (hqp/active_set.py).

Fuzz case ``scaled`` 2026006932 (the 10 000-case run, quadprog and numba through its
fallback): a level-3 row of norm 4e-6 has a unit slack 4.7e5 long, and the level QP's
variable ``v`` is that long. Its feasibility test, ``tol · (‖v‖ + ‖ẏ‖)``, let a lock of level 0
(a row of norm 2.8e5, not containing the slack) be violated by 15× the tolerance of ``ẏ``:
level 0 came out 1.4e-4 instead of 0. Each row is now judged against ``‖ẏ‖ + |M_i|·|v|``.
"""

from __future__ import annotations

import warnings

import fuzz_cases as F
import numpy as np
import pytest
from test_narrow_intervals import both_sides_rule

import hqp
import hqp.active_set
from hqp.active_set import LsiProblem
from hqp.numerics import DEFAULT_NUMERICS

lexmp = pytest.importorskip("lexmp")


def test_a_long_slack_does_not_loosen_the_rows_without_it():
    """v = (u, s): row 0 holds u ≤ 0 (a lock), row 1 is the slack's; s is 1e6 long."""
    M = np.eye(2)
    p = LsiProblem(np.eye(2), np.zeros(2), M, np.array([-np.inf, 0.0]), np.array([0.0, 2e6]), 1e3)
    tol = DEFAULT_NUMERICS.feasibility_tol
    off = np.array([1e-7, 1e6])  # u violates its bound by 1e-7 = 100 tol · ‖ẏ‖
    assert not p.feasible(off, tol)
    assert p.feasible(np.array([1e-10, 1e6]), tol)  # 0.1 tol · ‖ẏ‖: round-off, feasible
    # the scale is never above the normwise one: nothing is loosened
    assert np.all(p.own_scale(off) <= p.row_scale(off))


def _first_wrong(backend: str, seed: int) -> int | None:
    """The first level of fuzz ``scaled`` ``seed`` that ``backend`` misses (50-digit optimum)."""
    levels = F.case("scaled", seed)
    bounds = F.to_bounds(levels, F.n_vars(levels))
    exact = lexmp.solve(bounds)
    assert exact.certified
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = hqp.CascadeQP(backend).solve(F.to_hqp(levels))
    return F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals)


def _exact_everywhere(backend: str) -> bool:
    return _first_wrong(backend, 2026006932) is None


def test_scaled_2026006932_meets_the_50_digit_optimum(monkeypatch):
    assert _exact_everywhere("quadprog")
    # The refinement's added holds (hqp/refine.py) repair this case too; without them the
    # row test alone must do it ...
    import hqp.refine

    monkeypatch.setattr(hqp.refine, "MAX_ADDED_HOLDS", 0)
    assert _exact_everywhere("quadprog")
    # ... and the criterion can fail: with the normwise scale the cascade misses level 0 —
    # once a narrow interval is taken as active at both bounds too (with the nearer-bound rule
    # of hqp.active_set.active_rows the case is met even with the normwise scale:
    # docs/numerics.md §6, 2026-12-24).
    # And with the replacement of answers outside a bound beyond round-off (hqp.level_qp,
    # docs/numerics.md §2 step 4) the case is met even then: that rule is reverted too.
    import hqp.level_qp

    monkeypatch.setattr(LsiProblem, "own_scale", LsiProblem.row_scale)
    monkeypatch.setattr(hqp.active_set, "active_rows", both_sides_rule)
    monkeypatch.setattr(hqp.level_qp, "_inside_to_roundoff", lambda *args: None)
    assert not _exact_everywhere("quadprog")


@pytest.mark.filterwarnings("ignore")
def test_a_row_is_active_only_within_its_own_round_off(monkeypatch):
    """Fuzz ``scaled`` 1244004337 (fresh seed 1244): level 2's light rows (norms 5e-4 and 2e-5,
    far from their bounds) have unit slacks 5e3 long; against ``‖v‖`` a lock of level 1 (norm
    7.1e3) 1.7e-12 inside its bound read as active, the level was certified there, and level
    3's row of norm 1.7e5 saw the 1.2e-8 the lock was left short. Judged against its own
    terms, it is not active, and every backend meets every level."""
    for backend in ("osqp", "proxqp", "daqp", "quadprog"):
        if backend in hqp.available_backends():
            assert _first_wrong(backend, 1244004337) is None, backend
    # The criterion can fail: a row active within tol · ‖v‖ (the rule before), level 3 is missed.
    original = hqp.active_set.active_rows

    def normwise(p, v, tol):
        wide = LsiProblem(p.E, p.f, p.M, p.lo, p.up, p.offset)
        wide.own_scale = lambda u: np.full(p.M.shape[0], p.row_scale(u))  # type: ignore[method-assign]
        return original(wide, v, tol)

    monkeypatch.setattr(hqp.active_set, "active_rows", normwise)
    assert _first_wrong("quadprog", 1244004337) == 3
