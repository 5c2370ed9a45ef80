"""Rows whose interval is narrower than the activity tolerance (docs/numerics.md §2 step 3).

At ``‖ẏ‖`` = 1e5 the tolerance ``1e-9 · ‖ẏ‖`` of a polish guess is 1e-4 in a unit row's own
units: an interval 1e-4 wide is within it of *both* bounds. Taken as active at both, its
multiplier could have either sign, so the certificate could not see which bound the objective
wants, and the polish held every such row at its lower bound. Five cases of the fresh seed
2213 and one of seed 2026, wrong on every backend of the merged code, came from that: a row of
norm 3e3 … 2e6 with an interval 1e-6 … 5e-4 wide (unit) held at the bound the optimum does not
hold, and a lower level 1e-8 … 3e-6 (relative) off its optimum. A row is now active at its
nearer bound only (``lo == up`` rows at both: an equality, any sign).
"""

from __future__ import annotations

import fuzz_cases as F
import numpy as np
import pytest

import hqp
import hqp.active_set as AS
from hqp.active_set import LsiProblem
from hqp.backends import PREFERRED_BACKENDS
from hqp.numerics import DEFAULT_NUMERICS as NUM

BACKENDS = [b for b in PREFERRED_BACKENDS if b in hqp.available_backends()]


def without_the_rules_of_seed_1226(monkeypatch) -> None:
    """Leave out the two rules of fresh seed 1226 (2026-12-24, evening): the search among the
    neighbouring doubles (hqp/last_place.py) and the refinement's ties below a tenth of the
    exactness criterion (``TIE_FRACTION``). They reach many of the rows the older rules were
    written for, so each older rule's can-fail variant runs without them."""
    import hqp.cascade
    import hqp.level_order

    monkeypatch.setattr(hqp.cascade, "search_last_places", lambda levels, x: x)
    monkeypatch.setattr(hqp.level_order, "TIE_FRACTION", 0.0)
    # and the refinement of working-set minimisers (fresh seed 1242), which reaches some too
    monkeypatch.setattr(hqp.active_set, "refined_minimiser", lambda p, W, beta, t, num: t)


def both_sides_rule(p, v, tol):
    """The rule before the fix: a row within ``tol`` of a bound is active there, both if both."""
    y = p.M @ v
    scale = tol * p.row_scale(v)
    with np.errstate(invalid="ignore"):
        at_lo = np.isfinite(p.lo) & (np.abs(y - p.lo) <= scale)
        at_up = np.isfinite(p.up) & (np.abs(y - p.up) <= scale)
    return at_lo, at_up


def _narrow():
    """``min ½(v − 1)²`` on ``0 ≤ v ≤ 1e-4``, posed around a point of size 1e6: the
    optimum is the upper bound, and ``active_tol · (‖v‖ + 1e6)`` = 1e-3 exceeds the width."""
    one = np.ones((1, 1))
    return LsiProblem(one, np.ones(1), one, np.zeros(1), np.full(1, 1e-4), 1e6)


def test_a_row_within_tolerance_of_both_bounds_is_active_at_the_nearer_one():
    p = _narrow()
    at_lo, at_up = AS.active_rows(p, np.array([0.9e-4]), NUM.active_tol)
    assert not at_lo[0] and at_up[0]
    at_lo, at_up = AS.active_rows(p, np.array([0.1e-4]), NUM.active_tol)
    assert at_lo[0] and not at_up[0]
    # an equality row (lo == up) is at both: its multiplier has any sign
    eq = LsiProblem(p.E, p.f, p.M, np.zeros(1), np.zeros(1), 1e6)
    assert all(side[0] for side in AS.active_rows(eq, np.zeros(1), NUM.active_tol))
    # The criterion can fail: the rule before took the row as active at both bounds.
    assert all(side[0] for side in both_sides_rule(p, np.array([0.9e-4]), NUM.active_tol))


def test_the_certificate_sees_which_bound_of_a_narrow_interval_the_objective_wants(monkeypatch):
    p = _narrow()
    assert AS.certify(p, np.array([1e-4]), NUM, NUM.active_tol)  # the optimum
    assert not AS.certify(p, np.array([0.0]), NUM, NUM.active_tol)  # 1e-4 from it: wrong side
    v, ok = AS.polish(p, np.array([0.9e-4]), NUM)
    assert ok and v[0] == 1e-4
    # The criterion can fail: at both bounds, the wrong one is certified and polish goes there.
    monkeypatch.setattr(AS, "active_rows", both_sides_rule)
    assert AS.certify(p, np.array([0.0]), NUM, NUM.active_tol)
    v, ok = AS.polish(p, np.array([0.9e-4]), NUM)
    assert ok and v[0] == 0.0


def test_the_refinement_holds_a_narrow_interval_at_its_nearer_bound():
    """The refinement (hqp/refine.py) reads which rows the answer holds within
    ``feasibility_tol · ‖ẏ‖`` (unit rows) of a bound: at ‖ẏ‖ = 2e6 that is 2e-6, wider than
    this row's interval (1e-6). The answer is at the upper bound; held at the lower one, the
    correction would move it across the interval (fuzz ``scaled`` 2213006791: a row of norm
    1e6 with an interval 1.9e-6 wide moved off the 50-digit optimum's bound). Fails on the rule
    before (the lower bound whenever both are near: commit d969dd8)."""
    from hqp.answer_structure import AnswerStructure
    from hqp.hierarchy import stack

    level = stack([hqp.Inequality(np.array([[1e6, 0.0]]), np.zeros(1), np.ones(1))], 2)
    x = np.array([1e-6 * (1 - 1e-12), 2e6])  # the row at 1 − 1e-12: its upper bound
    assert AnswerStructure([level], x, NUM).h.tolist() == [1.0]
    x[0] = 1e-18  # and at the lower bound when that is the nearer one
    assert AnswerStructure([level], x, NUM).h.tolist() == [0.0]


def no_farther_than_the_rounded_optimum(bounds, exact, x) -> bool:
    """The fuzz benchmark's judgement (benchmarks/fuzz.py, ``_settle``): every level meets the
    50-digit optimum, or the case is beyond double precision (the optimum rounded to double
    misses it, first at level ``k_r``) and ``x`` misses no level before ``k_r`` and is no
    farther than the rounded optimum there (*unrepresentable*, not *wrong*)."""
    lexmp = pytest.importorskip("lexmp")
    want = exact.residuals
    got = lexmp.exact_residuals(bounds, x)
    k = F.first_wrong_level(got, want)
    if k is None:
        return True
    rounded = lexmp.exact_residuals(bounds, exact.x)
    k_r = F.first_wrong_level(rounded, want)
    if k_r is None or k < k_r:
        return False
    return k > k_r or abs(got[k] - want[k]) <= abs(rounded[k] - want[k])


def solved_scaled(seed: int, kernel: bool = False):
    """``scaled`` case ``seed``: the 50-digit module, its bounds and tasks, every backend's
    answer (and the kernel's, ``"numba"``, if ``kernel``) and the certified 50-digit optimum."""
    import warnings

    lexmp = pytest.importorskip("lexmp")
    levels = F.case("scaled", seed)
    bounds = F.to_bounds(levels, F.n_vars(levels))
    tasks = F.to_hqp(levels)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        answers = {b: hqp.CascadeQP(b).solve(tasks).x for b in BACKENDS}
        if kernel:
            answers["numba"] = hqp.CascadeQP("quadprog", kernel="numba").solve(tasks).x
    exact = lexmp.solve(bounds, list(answers.values()))
    assert exact.certified
    return lexmp, bounds, tasks, answers, exact


# (seed, first level wrong on quadprog with the rule before): a row of norm 3.4e3, 3.7e3, 1.5e5,
# 1.7e6, 3.4e5 and 7.5e4 with an interval 1.7e-4, 5e-4, 3.6e-7, 1.4e-6, … and 2.6e-5 wide
# (unit), held at the bound the 50-digit optimum does not hold.
CASES = [
    (2213006653, 5),
    (2213006656, 2),
    (2213006792, 6),
    (2213006814, 6),
    (2213006849, 2),  # beyond double precision at level 4 (below): unrepresentable there
    (2026006778, 9),
]


@pytest.mark.parametrize("seed, level", CASES)
@pytest.mark.filterwarnings("ignore")
def test_fuzz_cases_with_narrow_intervals_meet_the_50_digit_optimum(seed, level, monkeypatch):
    """Every backend meets the certified 50-digit optimum on every level (the answer evaluated
    exactly); with the rule before, quadprog misses it at ``level``."""
    lexmp, bounds, tasks, answers, exact = solved_scaled(seed)
    for b, x in answers.items():
        if seed == 2213006849:  # the rounded optimum misses level 4 by 1.15× the criterion
            assert no_farther_than_the_rounded_optimum(bounds, exact, x), b
            continue
        got = lexmp.exact_residuals(bounds, x)
        assert F.first_wrong_level(got, exact.residuals) is None, b
    # The criterion can fail: with a row active at both bounds, the level is missed.
    without_the_rules_of_seed_1226(monkeypatch)
    monkeypatch.setattr(AS, "active_rows", both_sides_rule)
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == level


@pytest.mark.filterwarnings("ignore")
def test_the_inward_step_trades_no_level_for_another():
    """``scaled`` 2213006791 (beyond double precision: level 2's rows, norm 1.5e6 at
    ‖ẏ‖ = 2.4e6, move by 8e-4 per unit in the last place; the 50-digit optimum rounded to
    double misses it by 17× the criterion): the refinement lands on that rounded optimum, and
    the last, inward step took level 2 from 1.7e-9 to 2.8e-9 for a met row of level 3 —
    accepted when the levels were compared at their rows' rounding
    (``hqp.refine._no_level_worse``). Now no level may be worse: every backend is no farther
    than the rounded optimum."""
    import hqp.refine

    lexmp, bounds, tasks, answers, exact = solved_scaled(2213006791)
    for b, x in answers.items():
        assert no_farther_than_the_rounded_optimum(bounds, exact, x), b
    # The criterion can fail: with the guard of before, level 2 is farther.
    with pytest.MonkeyPatch.context() as mp:
        without_the_rules_of_seed_1226(mp)
        mp.setattr(
            hqp.refine,
            "_no_level_worse_anywhere",
            lambda lv, x, c: hqp.refine._no_level_worse(lv, x, c, NUM),
        )
        x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert not no_farther_than_the_rounded_optimum(bounds, exact, x)


@pytest.mark.parametrize("seed", [2512007544, 5000144])
@pytest.mark.filterwarnings("ignore")
def test_rows_whose_multiplier_is_zero_to_round_off_are_tried_for_release(seed, monkeypatch):
    """``scaled`` 2512007544 (fresh seed 2512, every backend): a level-2 row held at its lower
    bound with a multiplier of 6e-18 — zero to the round-off of a gradient 4e-9, its sign not
    known — was kept; held at its upper bound instead, the level is 22 % lower (2.1e-7, the
    50-digit optimum; hqp read 2.7e-7). Such rows are tried by the objective too
    (hqp/active_set.py, ``_profitable_release``). ``scaled`` 5000144 (proxqp, level 3 0.6 %
    high) was the same."""
    lexmp, bounds, tasks, answers, exact = solved_scaled(seed)
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b
    # The criterion can fail: trying the wrong-signed rows only, a level is missed (without
    # the refined working-set minimiser too, which reaches 5000144's row as well).
    monkeypatch.setattr(AS, "refined_minimiser", lambda p, W, beta, t, num: t)
    signed_only = AS._wrong_sign_rows
    monkeypatch.setattr(
        AS,
        "_wrong_sign_rows",
        lambda p, v, W, side, num, tol, doubtful=False: signed_only(p, v, W, side, num, tol),
    )
    backend = "quadprog" if seed == 2512007544 else "proxqp"
    x = hqp.CascadeQP(backend).solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is not None
