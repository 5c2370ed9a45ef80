"""The last places of the answer (hqp/last_place.py) and the refinement's ties
(``hqp.numerics.TIE_FRACTION``): levels whose heavy rows are at the rounding of ẏ.

Both rules came from fresh seed 1226 (docs/numerics.md §6); each is checked on its own small
problem and on its fuzz case on every backend, against the 50-digit optimum of ``lexmp``.
"""

from __future__ import annotations

import fuzz_cases as F
import numpy as np
import pytest
from test_narrow_intervals import solved_scaled, without_the_rules_of_seed_1226

import hqp
import hqp.cascade
import hqp.refine as R
from hqp.backends import PREFERRED_BACKENDS
from hqp.exact import exact_residuals
from hqp.hierarchy import stack
from hqp.last_place import search_last_places

BACKENDS = [b for b in PREFERRED_BACKENDS if b in hqp.available_backends()]


def _heavy_row_level(x_exact: np.ndarray):
    """One equality row of norm ~3e6 that ``x_exact`` (exactly representable) meets exactly."""
    a = np.array([[1.0e6, -2.0e6, 1.5e6, 3.0]])
    b = a @ x_exact  # exact: every product and sum here is a small multiple of a power of 2
    assert exact_residuals(a, x_exact, b)[0] == 0.0
    return stack([hqp.Equality(a, b)], 4), a, b


def test_a_heavy_row_off_its_target_by_its_rounding_is_put_on_it_by_one_component(monkeypatch):
    """A row whose own rounding (``eps · |a|·|ẏ|`` = 0.1 here) dwarfs the criterion's residual
    1e-5: one unit in the last place of a large component leaves it 1.5e-5·… off, and the
    finest component (the fourth: ẏ₄ = 0.5) takes the residual to the rounding of that one
    (the sweeps of one component, without the moves of two)."""
    import hqp.last_place as LP

    monkeypatch.setattr(LP, "search_pairs", lambda levels, x, f_start: x)
    x_exact = np.array([65536.0, -32768.0, 16384.0, 0.5])
    level, a, b = _heavy_row_level(x_exact)
    x = x_exact.copy()
    x[0] = np.nextafter(x[0], np.inf)  # one unit in the last place: 1.5e-5 · 1e6 off
    off = abs(exact_residuals(a, x, b)[0])
    assert off > 1e-5
    found = search_last_places([level], x)
    assert abs(exact_residuals(a, found, b)[0]) < 1e-9 * off
    assert np.array_equal(found[:3], x[:3])  # only the finest component moved


def test_no_search_where_no_row_is_heavy():
    """Rows whose rounding is below ROUNDING_HANDOVER (every mission's) are left as they are."""
    a = np.array([[1.0, 2.0]])
    level = stack([hqp.Equality(a, np.array([1.0]))], 2)
    x = np.array([0.1, 0.45 + 1e-13])
    assert search_last_places([level], x) is x


def test_the_search_takes_no_point_worse_at_a_higher_level():
    """A lighter level above the heavy one: a move that puts the heavy row on its target but
    takes the level above off by more than a tie is refused."""
    x_exact = np.array([65536.0, -32768.0, 16384.0, 0.5])
    heavy, a, b = _heavy_row_level(x_exact)
    top = stack([hqp.Equality(np.array([[0.0, 0.0, 0.0, 1.0]]), np.array([0.5]))], 4)
    x = x_exact.copy()
    x[0] = np.nextafter(x[0], np.inf)
    found = search_last_places([top, heavy], x)
    assert found[3] == 0.5  # the top level keeps its exact 0: ẏ₄ does not move
    # the heavy row is put on its target by another component, or not at all
    assert abs(exact_residuals(a, found, b)[0]) <= abs(exact_residuals(a, x, b)[0])


def _case(seed):
    return solved_scaled(seed, kernel=True)


@pytest.mark.filterwarnings("ignore")
def test_a_level_at_the_rounding_of_its_heavy_rows_lands_on_a_double_that_meets_it(monkeypatch):
    """``scaled`` 1226004461 (fresh seed 1226): level 3's row of norm 1.8e6 at ‖ẏ‖ = 1.8e6
    moves by 2.8e-4 per unit in the last place; the converged refinement left it 3e-5 off
    (‖w‖² = 9e-10 on every backend, for an optimum of 0; the 50-digit optimum rounded to
    double reads 1.6e-11). The search moves single components: every backend meets it."""
    lexmp, bounds, tasks, answers, exact = _case(1226004461)
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b
    # The criterion can fail: without the search, level 3 is missed.
    monkeypatch.setattr(hqp.cascade, "search_last_places", lambda levels, x: x)
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == 3


@pytest.mark.filterwarnings("ignore")
def test_differences_no_criterion_sees_do_not_decide_before_a_lower_level(monkeypatch):
    """``scaled`` 1226004268: the second refinement step took level 0 (a row of norm 3e5) from
    5.6e-13 to 1.2e-13 and level 1 (norm 4.3e6) from 3.9e-11 to 1.25e-10, past the criterion
    (optimum 0 for both), and was kept because level 0 decided. Level 0's change is below a
    tenth of the criterion: a tie, and level 1 decides. The rule itself: two values within
    ``TIE_FRACTION · 1e-10`` compare equal, one beyond it does not."""
    level = stack([hqp.Equality(np.eye(2), np.zeros(2))], 2)
    x = np.zeros(2)  # ‖w‖² = 0, and no band of rounding at ẏ = 0
    assert R._lex_compare([level], np.array([3e-6, 0.0]), x) == 0  # 9e-12 < 1e-11: a tie
    assert R._lex_compare([level], np.array([4e-6, 0.0]), x) == 1  # 1.6e-11 > 1e-11: worse
    lexmp, bounds, tasks, answers, exact = _case(1226004268)
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b
    # The criterion can fail: with neither rule of seed 1226, level 1 is missed.
    without_the_rules_of_seed_1226(monkeypatch)
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == 1


@pytest.mark.filterwarnings("ignore")
def test_the_search_trades_no_level_for_another(monkeypatch):
    """``scaled`` 1227003870 (fresh seed 1227): judged lexicographically, a move in the last
    places took level 2 from 5.2e-11 to 0 (both the optimum 0 to the criterion) and level 5
    from 1.2e-12 to 1e-7. The search keeps a move only if no level is worse beyond a tie, or
    a level above them all is better by a difference the criterion sees (0 → 5.2e-11 is not
    one)."""
    import hqp.last_place as LP
    import hqp.level_order as LO

    lexmp, bounds, tasks, answers, exact = _case(1227003870)
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b
    # The criterion can fail: with the lexicographic judgement and moves of one component
    # (as when the case was found; the moves of two meet level 5 even so), level 5 is missed.
    monkeypatch.setattr(
        LP, "improves", lambda levels, fa, fb, scale: LO.lex_order(levels, fa, fb, scale) < 0
    )
    monkeypatch.setattr(LP, "search_pairs", lambda levels, x, f_start: x)
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == 5


def _one_component_only(monkeypatch):
    import hqp.last_place as LP

    monkeypatch.setattr(LP, "search_pairs", lambda levels, x, f_start: x)
    monkeypatch.setattr(LP, "search_box", lambda levels, x, f_start: x)


def _no_box(monkeypatch):
    import hqp.last_place as LP

    monkeypatch.setattr(LP, "search_box", lambda levels, x, f_start: x)


@pytest.mark.filterwarnings("ignore")
def test_a_level_the_criterion_sees_better_comes_before_the_levels_below(monkeypatch):
    """``scaled`` 1230003776 (fresh seed 1230): level 1's rows of norm 7.6e5–2.2e6 at
    ‖ẏ‖ = 1.1e7 move by 5e-3 per unit in the last place; the refined answer left level 1 at
    7.3e-10 (optimum 0, the rounded optimum 5.7e-11), two units in one component from the
    rounded optimum. The move that meets level 1 makes levels 6 and 7 worse, so a search that
    traded no level for another refused it. Level 1 comes first, and 7.3e-10 → 5.7e-11 is a
    difference the criterion sees (:func:`hqp.level_order.visibly_better`): with moves of one
    component, every level down to 6 is met, and level 7 (the rounded optimum misses it by
    57×) only by the moves of two (:mod:`hqp.last_place_pairs`, below)."""
    import hqp.last_place as LP
    import hqp.level_order as LO

    lexmp, bounds, tasks, answers, exact = solved_scaled(1230003776, kernel=True)
    rounded = lexmp.exact_residuals(bounds, exact.x)
    assert F.first_wrong_level(rounded, exact.residuals) == 7  # the rounded optimum misses 7
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b
    _one_component_only(monkeypatch)
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == 7
    # The criterion can fail: trading no level for another, level 1 is missed.
    monkeypatch.setattr(LP, "improves", LO.better_nowhere_worse)
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == 1


# (seed, the first level missed with moves of one component only): the rounded 50-digit
# optimum misses the criterion at 7, 4 and 5 (1230003776, 1233004393, 2213006724).
PAIR_CASES = [(1230003776, 7), (1233004393, 7), (2213006724, 5)]


@pytest.mark.filterwarnings("ignore")
@pytest.mark.parametrize("seed, level", PAIR_CASES)
def test_levels_the_rounded_optimum_misses_are_met_by_moving_two_components(
    seed, level, monkeypatch
):
    """Fuzz cases whose 50-digit optimum rounded to double misses a level's criterion (heavy
    rows, ‖ẏ‖ ~ 1e7): a double a few units away in two components meets every level, on every
    backend and the kernel (docs/numerics.md §2 step 10)."""
    lexmp, bounds, tasks, answers, exact = solved_scaled(seed, kernel=True)
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, exact.x), exact.residuals) is not None
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b
    # The criterion can fail: with moves of one component only.
    _one_component_only(monkeypatch)
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == level


def _two_heavy_rows():
    """Two equality rows of norm ~3e6 that ``x_exact`` (exactly representable) meets exactly."""
    a = np.array([[1.0e6, -2.0e6, 1.5e6, 3.0, 5.0], [2.0e6, 1.0e6, -1.0e6, 7.0, 2.0]])
    x_exact = np.array([65536.0, -32768.0, 16384.0, 0.5, 0.25])
    b = a @ x_exact
    assert not exact_residuals(a, x_exact, b).any()
    return stack([hqp.Equality(a, b)], 5), a, b, x_exact


def test_two_heavy_rows_off_by_two_components_are_put_back_by_a_move_of_two(monkeypatch):
    """Two heavy rows, each off by its rounding because ẏ₁ and ẏ₂ are one unit off: no single
    component moves both back (their residuals are not in the ratio of any column), a move of
    both does — the search finds it, the sweeps of one component alone do not."""
    level, a, b, x_exact = _two_heavy_rows()
    x = x_exact.copy()
    x[:2] = np.nextafter(x[:2], np.inf)
    off = exact_residuals(a, x, b)
    assert np.all(off != 0) and off @ off > 1e-10  # ‖w‖² beyond the criterion's 1e-10
    found = search_last_places([level], x)
    assert np.array_equal(found, x_exact)
    _one_component_only(monkeypatch)
    alone = search_last_places([level], x)
    assert np.any(exact_residuals(a, alone, b) != 0)


def test_the_moves_of_two_are_predicted_as_evaluated():
    """The search's linear prediction of every move's level value is the exact evaluation at
    the moved double (to rounding), for moves that cross no power of 2."""
    from hqp.last_place_pairs import Moves

    level, a, b, x_exact = _two_heavy_rows()
    x = x_exact + np.array([3, -2, 1, 0, 0]) * np.spacing(np.abs(x_exact))
    moves = Moves([level], x, float(np.linalg.norm(x)))
    found, predicted = moves.improving(np.array([np.inf]))
    assert found.shape[0] > 10
    for move, f in zip(found, predicted, strict=True):
        moved = x + moves.dense(move) * np.spacing(np.abs(x))
        w = exact_residuals(a, moved, b)
        assert f[0] == pytest.approx(w @ w, rel=1e-9, abs=1e-30)


def test_the_comparisons_broadcast_over_candidates_as_they_judge_one():
    """``improves`` and its two parts on many candidates at once give, row by row, what the
    definitions written as loops give (random level values, ties and visible gains mixed)."""
    import hqp.level_order as LO

    rng = np.random.default_rng(7)
    levels = [stack([hqp.Equality(rng.normal(size=(2, 3)), np.zeros(2))], 3) for _ in range(4)]
    fb = 10.0 ** rng.uniform(-14, -8, size=4)
    fa = fb * (1 + rng.choice([-1.0, 1.0], size=(500, 4)) * 10.0 ** rng.uniform(-4, 2, (500, 4)))
    fa = np.abs(fa)
    scale = 1e3

    def loop_tie(level, a, c):
        band = (1e-2 * np.finfo(float).eps * level.norm * scale) ** 2
        return max(band, 0.1 * (1e-10 + 1e-8 * min(a, c)))

    def loop_better_nowhere_worse(f):
        better = False
        for level, a, c in zip(levels, f, fb, strict=True):
            if a > c + loop_tie(level, a, c):
                return False
            better = better or a < c - loop_tie(level, a, c)
        return better

    def loop_visibly_better(f):
        for level, a, c in zip(levels, f, fb, strict=True):
            if a > c + loop_tie(level, a, c):
                return False
            if c - a > 1e-10 + 1e-8 * a:
                return True
        return False

    bnw = LO.better_nowhere_worse(levels, fa, fb, scale)
    vis = LO.visibly_better(levels, fa, fb, scale)
    assert list(bnw) == [loop_better_nowhere_worse(f) for f in fa]
    assert list(vis) == [loop_visibly_better(f) for f in fa]
    assert list(LO.improves(levels, fa, fb, scale)) == list(bnw | vis)
    assert 0 < bnw.sum() < 500 and 0 < vis.sum() < 500  # the draw has both outcomes


@pytest.mark.filterwarnings("ignore")
def test_two_readings_are_compared_with_ties_within_the_rounding_band_only(monkeypatch):
    """``near-singular`` 1235004322 (fresh seed 1235): the first reading's level 1 reads
    6.9e-21 against the second's 9.6e-22 (optimum 0; rounding band 1e-23) and buys level 3 a
    value 3.4e-8 relative *below* its optimum. With the criterion's ties that reading was kept
    on every solver; compared within the rounding band, the second (the rounded optimum) is."""
    levels = F.case("near-singular", 1235004322)
    bounds = F.to_bounds(levels, F.n_vars(levels))
    tasks = F.to_hqp(levels)
    lexmp = pytest.importorskip("lexmp")
    answers = {b: hqp.CascadeQP(b).solve(tasks).x for b in BACKENDS}
    exact = lexmp.solve(bounds, list(answers.values()))
    assert exact.certified
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b
    # The criterion can fail: with the criterion's ties, level 3 is missed.
    monkeypatch.setattr(R, "_reading_compare", lambda levels, a, b, _: R._lex_compare(levels, a, b))
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == 3


# (seed, variables): the rounded 50-digit optimum misses level 0 by 160× and 785× the
# criterion, and so did every solver with moves of one and two components.
BOX_CASES = [(1239004310, 4), (1234004146, 4)]


@pytest.mark.filterwarnings("ignore")
@pytest.mark.parametrize("seed, n", BOX_CASES)
def test_a_level_only_a_move_of_every_component_meets_is_met_on_small_stacks(seed, n, monkeypatch):
    """``scaled`` 1239004310 and 1234004146 (4 variables, ‖ẏ‖ ~ 1e7, level 0's rows up to
    ~1e6, its optimum 0): the doubles that meet level 0 are moves of all four components
    (1239004310: (5, −3, 6, −5) units, found by exhaustive search), which the moves of one and
    two do not reach. The box of :mod:`hqp.last_place_box` (±6 units at 4 variables) does, on
    every backend and the kernel."""
    from hqp.last_place_box import box_units

    lexmp, bounds, tasks, answers, exact = solved_scaled(seed, kernel=True)
    assert exact.x.size == n and box_units(n) == 6
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, exact.x), exact.residuals) == 0
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b
    # The criterion can fail: without the box, level 0 is missed.
    _no_box(monkeypatch)
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == 0


def test_the_box_holds_at_most_its_budget_and_no_more_units_than_the_pairs():
    from hqp.last_place_box import box_units
    from hqp.numerics import BOX_MOVE_BUDGET, BOX_MOVE_VARIABLES, PAIR_MOVE_UNITS

    for n in range(1, BOX_MOVE_VARIABLES + 1):
        k = box_units(n)
        assert 1 <= k <= PAIR_MOVE_UNITS and (2 * k + 1) ** n <= BOX_MOVE_BUDGET, n
        assert k == PAIR_MOVE_UNITS or (2 * k + 3) ** n > BOX_MOVE_BUDGET, n  # the largest
    assert box_units(BOX_MOVE_VARIABLES + 1) == 0 and box_units(0) == 0


def _unmet_heavy_level():
    """Level 0 fixes ẏ₂ = 1 by a row of norm 1e-8; level 1's two rows of norm 1e6 conflict
    (optimum 2, at ẏ = (1e4, 1), exactly representable)."""
    tasks = [
        [hqp.Equality(np.array([[0.0, 1e-8]]), np.array([1e-8]))],
        [hqp.Equality(np.array([[1e6, 1e3], [1e6, 0.0]]), np.array([1e10 + 1001.0, 1e10 - 1.0]))],
    ]
    return tasks, [stack(level, 2) for level in tasks], np.array([1.0e4, 1.0])


def test_a_row_off_its_target_beyond_its_rounding_is_not_cancelled(monkeypatch):
    """Cancelling a heavy row of a level its optimum does not meet (off by 1, its rounding
    2.2e-6) takes ẏ₂ 1e-3 away (4.5e12 units): level 0 loses 1e-22, within its tie, and level
    1 drops to 1, *below* its optimum 2. The search leaves such rows alone (fuzz ``scaled``
    1242004183)."""
    import hqp.last_place as LP

    tasks, levels, x_opt = _unmet_heavy_level()
    assert np.array_equal(search_last_places(levels, x_opt), x_opt)
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert exact_residuals(levels[1].J, x, levels[1].lower) @ exact_residuals(
        levels[1].J, x, levels[1].lower
    ) == pytest.approx(2.0, rel=1e-12)
    # The criterion can fail: trying every heavy row, level 1 goes below its optimum.
    monkeypatch.setattr(LP, "_at_rounding", lambda level, i, x, w: True)
    moved = search_last_places(levels, x_opt)
    w = exact_residuals(levels[1].J, moved, levels[1].lower)
    assert w @ w < 1.5


@pytest.mark.filterwarnings("ignore")
def test_levels_at_zero_are_not_traded_for_a_lower_level_below_its_optimum(monkeypatch):
    """Fuzz ``scaled`` 1242004183: levels 0–4 at 0, level 5 at 2.1e12; cancelling a row of level
    5 put it 4.7e-8 relative below its optimum on every backend and the kernel."""
    import hqp.last_place as LP

    lexmp, bounds, tasks, answers, exact = solved_scaled(1242004183, kernel=True)
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b
    monkeypatch.setattr(LP, "_at_rounding", lambda level, i, x, w: True)
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == 5
