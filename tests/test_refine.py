"""The last wrong levels of the fuzz classes ``scaled`` and ``near-singular`` (docs/numerics.md §6).

Each cause found has its fuzz case here, judged against the independent references: the strict
lexicographic solver ``lexref`` and, where double precision cannot settle a level, its 50-digit
check ``lexmp`` (mpmath).
"""

from __future__ import annotations

import warnings
from fractions import Fraction

import fuzz_cases as F
import lexref
import numpy as np
import pytest
from test_narrow_intervals import both_sides_rule, solved_scaled, without_the_rules_of_seed_1226

import hqp
import hqp.active_set
import hqp.cascade
import hqp.refine as R
from hqp.answer_structure import AnswerStructure
from hqp.backends import PREFERRED_BACKENDS
from hqp.exact import exact_residuals

BACKENDS = [b for b in PREFERRED_BACKENDS if b in hqp.available_backends()]


def _solve(name, seed, backend="quadprog"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return hqp.CascadeQP(backend).solve(F.to_hqp(F.case(name, seed)))


def _bounds(name, seed):
    levels = F.case(name, seed)
    return F.to_bounds(levels, F.n_vars(levels))


def _osqp_meets_the_50_digit_optimum(lexmp, seed):
    """``scaled`` case ``seed`` on osqp (skipped without it): its bounds and the certified
    50-digit optimum, every level of which osqp's answer meets."""
    if "osqp" not in BACKENDS:
        pytest.skip("osqp not installed")
    bounds = _bounds("scaled", seed)
    sol = _solve("scaled", seed, "osqp")
    exact = lexmp.solve(bounds, [sol.x])
    assert exact.certified
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) is None
    return bounds, exact


def _normwise_resolution(delta, x):
    """The rule before 2026-12-24: a correction below ``n · eps · ‖ẏ‖`` is within the last
    places of ẏ (hqp.refine._below_resolution is componentwise)."""
    return not np.linalg.norm(delta) > x.size * np.finfo(float).eps * np.linalg.norm(x)


def test_exact_residuals_are_correctly_rounded():
    rng = np.random.default_rng(3)
    A = rng.standard_normal((6, 9)) * 10 ** rng.uniform(-6, 6, (6, 1))
    x = rng.standard_normal(9) * 1e6
    b = A @ x  # cancels to round-off: plain arithmetic keeps no correct digit
    got = exact_residuals(A, x, b)
    for i in range(6):
        products = (Fraction(a) * Fraction(v) for a, v in zip(A[i], x, strict=True))
        exact = sum(products) - Fraction(b[i])
        assert got[i] == float(exact)
    plain = A @ x - b
    assert np.any(plain != got)  # the criterion can fail: plain arithmetic is not exact


def test_exact_interval_residuals_take_the_bound_into_the_exact_sum():
    """Each entry is the correctly rounded distance of ``A x`` to its interval (0 inside),
    the bound inside the exact sum: ``A x`` rounded first sees a residual only to the bound's
    own last place."""
    from hqp.exact import exact_interval_residuals

    rng = np.random.default_rng(4)
    A = rng.standard_normal((8, 5)) * 1e6
    x = rng.standard_normal(5) * 1e5
    y = A @ x
    lo = np.where(rng.random(8) < 0.3, -np.inf, y + rng.choice([-1, 1], 8) * 1e-6)
    up = np.where(rng.random(8) < 0.3, np.inf, np.maximum(lo, y + rng.choice([-1, 1], 8) * 1e-6))
    up[0] = lo[0]  # an equality row
    got = exact_interval_residuals(A, x, lo, up)
    for i in range(8):
        ax = sum(Fraction(a) * Fraction(v) for a, v in zip(A[i], x, strict=True))
        below = ax - Fraction(lo[i]) if np.isfinite(lo[i]) and ax < Fraction(lo[i]) else 0
        above = ax - Fraction(up[i]) if np.isfinite(up[i]) and ax > Fraction(up[i]) else 0
        assert got[i] == float(below or above)
    # The criterion can fail: rounded first, the row's value is 1e-6 from a bound of 1e11
    # only to that bound's last place (1.5e-5).
    from hqp.tasks import interval_residual

    rounded_first = interval_residual(exact_residuals(A, x, np.zeros(8)), lo, up)
    assert np.any(rounded_first != got)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize(
    "name, seed",
    [
        # an answer 4e8 out along a weak direction, ẏ formed there: locks broken by 1e-7
        ("near-singular", 7000045),
        # a step 1e8 long in a light slack leaked into the held rows (active set)
        ("scaled", 77000317),
        # the minimum-change step not certified: the far-out optimum kept (‖ẏ‖ 6e8)
        ("near-singular", 77000347),
        # proxqp: "minimum-change step not certified" (level 1: 1.5e-8, exact ~0)
        ("near-singular", 20),
    ],
)
def test_fuzz_cases_of_each_cause_meet_the_reference_on_every_level(name, seed, backend):
    bounds = _bounds(name, seed)
    ref = lexref.solve(bounds)
    sol = _solve(name, seed, backend)
    if ref.certified:
        assert F.first_wrong_level(sol.residuals, ref.residuals) is None
        return
    # With numpy 2.4 / scipy 1.17 lexref's final stage no longer certifies ``scaled`` 77000317
    # (its drift check): the 50-digit solve judges instead, the answer evaluated exactly.
    lexmp = pytest.importorskip("lexmp")
    exact = lexmp.solve(bounds)
    assert exact.certified
    got = lexmp.exact_residuals(bounds, sol.x)
    assert F.first_wrong_level(got, exact.residuals) is None


@pytest.mark.parametrize("seed", [77000312, 77000309])
def test_refinement_puts_near_singular_levels_on_their_50_digit_optimum(seed, monkeypatch):
    """Round-off of the locks' residuals (eps · ‖ẏ‖ at ‖ẏ‖ = 1e6 … 6e7) leaves ẏ free along a
    direction they see with σ ≈ 1e-6: a lower level then comes out 1e-7 too low. The exact
    optimum (50 digits, KKT-certified) is met once the answer is refined; the reference, in
    double precision, is itself 1e-8 … 5e-8 away from it on these cases."""
    lexmp = pytest.importorskip("lexmp")
    bounds = _bounds("near-singular", seed)
    exact = lexmp.solve(bounds)
    assert exact.certified
    for backend in BACKENDS:
        sol = _solve("near-singular", seed, backend)
        assert F.first_wrong_level(sol.residuals, exact.residuals) is None, backend
    if seed == 77000309:
        return  # unrefined, this one is met too with numpy 2.4 / scipy 1.17 (main as well)
    # The criterion can fail: without the refinement the same cascade misses the optimum.
    monkeypatch.setattr(hqp.cascade, "refine", lambda levels, x, num, finish: finish(levels, x))
    unrefined = _solve("near-singular", seed)
    assert F.first_wrong_level(unrefined.residuals, exact.residuals) is not None


@pytest.mark.parametrize(
    "seed, level",
    [(2026006923, 3), (77000718, 6)],  # 10 000-case run: every backend; and quadprog, numba
)
def test_refinement_holds_the_rows_its_correction_would_cross(seed, level, monkeypatch):
    """The structure read off the answer misses a row the exact optimum holds (2026006923: a
    level-1 row 2.5e-6 inside its bound in the answer, on it in 50 digits; level 2 came out
    4.8e-9 high and level 3 1.4e-8). The correction then crosses that row; held there (the
    first row the step meets, as an active set's ratio test), the refinement lands on the
    certified 50-digit optimum on every level."""
    lexmp = pytest.importorskip("lexmp")
    bounds = _bounds("scaled", seed)
    exact = lexmp.solve(bounds)
    assert exact.certified
    sol = _solve("scaled", seed, "quadprog")
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) is None
    # The criterion can fail: without the added holds the refinement is refused (once a narrow
    # interval is taken as active at both bounds too: with the nearer-bound rule the level QPs
    # already end on the optimum's structure here, docs/numerics.md §6, 2026-12-24).
    import hqp.refine

    monkeypatch.setattr(hqp.refine, "MAX_ADDED_HOLDS", 0)
    monkeypatch.setattr(hqp.active_set, "active_rows", both_sides_rule)
    sol = _solve("scaled", seed, "quadprog")
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) == level


@pytest.mark.parametrize(
    "seed, backend", [(2026006824, "quadprog"), (2026006824, "proxqp"), (4242012739, "daqp")]
)
def test_met_rows_left_outside_by_round_off_are_met_exactly(seed, backend, monkeypatch):
    """A row of norm 2.6e6 at ‖ẏ‖ = 2.3e4 moves by 6e-6 per unit in the last place of ẏ: left
    outside its bound by two of them, level 0 read ‖w‖² = 5e-10 for an optimum of 0. Aimed a
    few roundings inside the bound, the rounded answer meets it (the level is exact)."""
    lexmp = pytest.importorskip("lexmp")
    bounds = _bounds("scaled", seed)
    exact = lexmp.solve(bounds)
    assert exact.certified
    sol = _solve("scaled", seed, backend)
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) is None
    # The criterion can fail: without that last step (and without the sub-resolution
    # corrections, which reach some of these rows too) level 0 is missed — once a narrow
    # interval is taken as active at both bounds and the resolution of ẏ is normwise, as
    # before 2026-12-24 (with those two rules the case is met without them, numerics.md §6).
    import hqp.refine

    without_the_rules_of_seed_1226(monkeypatch)
    monkeypatch.setattr(hqp.active_set, "active_rows", both_sides_rule)
    monkeypatch.setattr(hqp.refine, "_below_resolution", _normwise_resolution)
    monkeypatch.setattr(hqp.refine, "_onto_met_rows", lambda levels, x, num, *_: x)
    monkeypatch.setattr(hqp.refine, "_lex_compare", lambda levels, a, b: 0)
    sol = _solve("scaled", seed, backend)
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) == 0


# 2026006082: level 4 on this machine (numpy 2.4.6, scipy 1.17.1, OpenBLAS), the merged code of
# 2026-12-22 too (its level 2 is 5.2e-11 there, inside the criterion); 2 where it was found.
@pytest.mark.parametrize("seed, level", [(2026006082, 4), (2026006447, 0), (2026006602, 0)])
def test_corrections_within_the_last_places_are_kept_where_they_make_a_level_better(
    seed, level, monkeypatch
):
    """Rows of norm 4e5 … 2e6 at ‖ẏ‖ = 1e5 … 6e5 whose level optimum is 0, left a few units in
    the last place of ẏ off (‖w‖² 4e-10 … 1.2e-9, every backend; the 50-digit optimum rounded
    to double meets them): the refinement's correction is below the resolution of ẏ, and is
    kept where, evaluated exactly, it makes a level better before any is worse. Cases the
    reference does not certify: judged by the 50-digit solve alone."""
    lexmp = pytest.importorskip("lexmp")
    bounds = _bounds("scaled", seed)
    sol = _solve("scaled", seed)
    exact = lexmp.solve(bounds, [sol.x])
    assert exact.certified
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) is None
    import hqp.refine

    without_the_rules_of_seed_1226(monkeypatch)
    monkeypatch.setattr(hqp.refine, "_lex_compare", lambda levels, a, b: 0)
    monkeypatch.setattr(hqp.refine, "_onto_met_rows", lambda levels, x, num, *_: x)
    # (and the normwise resolution of before: componentwise, these corrections are not
    # within the last places of ẏ, and are applied without the guard)
    monkeypatch.setattr(hqp.refine, "_below_resolution", _normwise_resolution)
    sol = _solve("scaled", seed)
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) == level


def test_met_rows_the_inward_step_pushes_out_are_aimed_inside_too(monkeypatch):
    """``scaled`` 2213006725 on osqp (fresh seed 2213): a level-3 row of norm 3.2e6, its
    interval 1.6e-7 wide, left 4.6e-12 (unit; 1.5 units in the last place of ẏ) outside its
    upper bound — level 3 read ‖w‖² = 2.1e-10 for an optimum of 0. Aimed inside, the step
    pushed another met row out by 4e-14 and was refused; that row is now aimed inside too
    (docs/numerics.md §2 step 10), and every level meets the 50-digit optimum."""
    lexmp = pytest.importorskip("lexmp")
    bounds, exact = _osqp_meets_the_50_digit_optimum(lexmp, 2213006725)
    # The criterion can fail: with no row added to the aimed ones, level 3 is missed (with the
    # normwise resolution of ẏ: the componentwise one applies the refinement's own correction
    # here before the last step, and that meets level 3 too).
    import hqp.refine

    without_the_rules_of_seed_1226(monkeypatch)
    monkeypatch.setattr(hqp.refine, "MAX_ADDED_HOLDS", 0)
    monkeypatch.setattr(hqp.refine, "_below_resolution", _normwise_resolution)
    # and with the structure read as before 1224003697 (rows outside beyond their rounding
    # held), which also meets level 3 here
    monkeypatch.setattr(hqp.refine, "_reads_differently", lambda *a: False)
    sol = _solve("scaled", 2213006725, "osqp")
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) == 3


def test_the_resolution_of_the_answer_is_componentwise():
    """A correction is within the last places of ẏ when no component moves by more than one
    unit in its own last place; 39 units of a component 1e3 times smaller than ‖ẏ‖ are a real
    correction, though far below ``n · eps · ‖ẏ‖``."""
    from hqp.refine import _below_resolution

    x = np.array([1e5, 1e2, 0.0])
    assert _below_resolution(np.spacing(x) * [1, -1, 0], x)
    assert _below_resolution(np.zeros(3), x)
    step = np.array([0.0, 39 * np.spacing(1e2), 0.0])
    assert not _below_resolution(step, x)
    assert not _below_resolution(np.array([0.0, 0.0, 1e-300]), x)  # a component at 0 moves
    assert _normwise_resolution(step, x)  # the criterion can fail: normwise, it is "rounding"


@pytest.mark.parametrize("seed, backend, level", [(2213006768, "osqp", 2), (2412007270, "osqp", 5)])
def test_corrections_beyond_one_unit_of_a_component_are_applied(seed, backend, level, monkeypatch):
    """Fresh seeds 2213 and 2412 on osqp: the refinement's correction, the 50-digit optimum
    rounded to double (to the bit on 2213006768), moved components by up to 39 units in their
    last place — below ``n · eps · ‖ẏ‖``, so it was judged as rounding and refused for a level
    at 2e-23 → 4e-23; level 2 stayed at 2.5e-10 (optimum 0, rounded optimum 5e-12)."""
    lexmp = pytest.importorskip("lexmp")
    if backend not in BACKENDS:
        pytest.skip(f"{backend} not installed")
    bounds = _bounds("scaled", seed)
    sol = _solve("scaled", seed, backend)
    exact = lexmp.solve(bounds, [sol.x])
    assert exact.certified
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) is None
    import hqp.refine  # the criterion can fail: with the normwise resolution, level is missed

    without_the_rules_of_seed_1226(monkeypatch)
    monkeypatch.setattr(hqp.refine, "_below_resolution", _normwise_resolution)
    # and without the polish: since its lower levels are corrected again (2026-12-25) it meets
    # 2412007270 there as well
    monkeypatch.setattr(hqp.refine, "_polished", lambda levels, x, num: x)
    sol = _solve("scaled", seed, backend)
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) == level


def test_the_second_refinement_step_is_judged_as_rounding(monkeypatch):
    """``scaled`` 2712008258 on osqp (fresh seed 2712): the second refinement step moved a
    component 16 units in its last place and took level 5 from 3.9e-11 to 1.1e-10 (optimum 0).
    It corrects the first step's own rounding, below ``n · eps · ‖ẏ‖``, and is judged as such
    a correction: kept only where it makes a level better before any is worse."""
    lexmp = pytest.importorskip("lexmp")
    import hqp.refine

    bounds, exact = _osqp_meets_the_50_digit_optimum(lexmp, 2712008258)
    # The criterion can fail: the componentwise resolution for every step misses level 5.
    without_the_rules_of_seed_1226(monkeypatch)
    monkeypatch.setattr(hqp.refine, "_below_normwise_resolution", hqp.refine._below_resolution)
    sol = _solve("scaled", 2712008258, "osqp")
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) == 5


def test_rows_left_outside_beyond_their_rounding_are_read_as_slack_rows(monkeypatch):
    """``scaled`` 1224003697 (fresh seed 1224; judged by the 50-digit solve alone): a level-6
    row of norm 3.9e5 that the optimum leaves 0.116 outside its bound (1.6e3 units of its own
    rounding, 3e-7 as a unit row at ‖ẏ‖ = 1.2e6 — below the held test's 1.2e-6) was read as
    held, the correction of that infeasible level moved ẏ by 1.1e6, and every refinement was
    refused: a level-4 row of norm 4.1e6 left 2.2e-4 outside (0.3 of its rounding) kept level
    4 at 4.8e-8 (daqp) and 2.1e-9 (proxqp) for an optimum of 0. Read as a slack row too
    (hqp/refine.py, ``refine``), every backend lands on the 50-digit optimum rounded to double.
    The structure of a one-row level shows the rule; the case on every backend shows its use."""
    import hqp.refine as R
    from hqp.hierarchy import stack
    from hqp.numerics import DEFAULT_NUMERICS as NUM

    lexmp = pytest.importorskip("lexmp")
    row = hqp.Inequality(np.array([[1.0, 1.0]]), np.full(1, 1e6), np.full(1, np.inf))
    level = stack([row], 2)
    x = np.array([-1e-7, 1e6])  # 1e-7 outside: below 1e-12 · ‖ẏ‖, beyond eps · |J|·|ẏ| = 2e-10
    assert AnswerStructure([level], x, NUM).h.tolist() == [1e6]  # held, as before
    read = AnswerStructure([level], x, NUM, outside_as_slack=True)
    assert read.H.shape[0] == 0 and read.ls[0][0].shape[0] == 1  # a slack row at its bound
    x[0] = -1e-11  # outside by less than its rounding: held either way
    assert AnswerStructure([level], x, NUM, outside_as_slack=True).h.tolist() == [1e6]

    _, bounds, tasks, answers, exact = solved_scaled(1224003697)
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # The criterion can fail: with the structure read as before, level 4 is missed.
        without_the_rules_of_seed_1226(monkeypatch)
        monkeypatch.setattr(R, "_reads_differently", lambda *a: False)
        x = hqp.CascadeQP("daqp" if "daqp" in BACKENDS else "proxqp").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == 4


def test_met_rows_outside_beyond_their_rounding_are_read_as_slack_rows_too(monkeypatch):
    """``scaled`` 1226003904 (fresh seed 1226; judged by the 50-digit solve alone): a level-8
    row left 3e-7 outside its bound at ‖ẏ‖ = 2.2e5 (within ``active_tol · ‖ẏ‖``, so neither
    slack nor held: met) was read as met; the correction of its level then moved ẏ by 5.2e5
    and was refused, and level 0 (a row of norm 2.2e6) stayed at 5e-10 for an optimum of
    1.1e-12 on osqp, proxqp, quadprog and the kernel. The second reading of 1224003697 (held
    rows outside beyond their rounding are slack rows) is now also taken when it changes a met
    row that is not held. The structure of a one-row level shows the rule; the case on every
    backend shows its use."""
    import hqp.refine as R
    from hqp.hierarchy import stack
    from hqp.numerics import DEFAULT_NUMERICS as NUM

    lexmp = pytest.importorskip("lexmp")
    row = hqp.Inequality(np.array([[1.0, 1.0]]), np.full(1, 1e6), np.full(1, np.inf))
    level = stack([row], 2)
    x = np.array([-1e-5, 1e6])  # outside by 1e-5: not held (> 1.4e-6), not slack (< 1e-3)
    plain = AnswerStructure([level], x, NUM)
    assert plain.H.shape[0] == 0 and plain.ls[0][0].shape[0] == 0  # met, free
    assert R._reads_differently([level], x, NUM)  # a slack row at its lower bound when exact
    x[0] = -1e-11  # outside by less than its rounding (2.2e-10): held either way
    assert not R._reads_differently([level], x, NUM)

    _, bounds, tasks, answers, exact = solved_scaled(1226003904)
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")

        # The criterion can fail: with only held rows compared (the rule of 1224003697),
        # level 0 is missed.
        def held_only(levels, x, num):
            held = AnswerStructure(levels, x, num)._held
            return bool((held & ~AnswerStructure(levels, x, num, True)._held).any())

        without_the_rules_of_seed_1226(monkeypatch)
        monkeypatch.setattr(R, "_reads_differently", held_only)
        x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == 0


def test_a_level_difference_below_the_values_last_place_is_evaluated_exactly():
    """Two points whose level values (1.0625) round to the same double differ by 2⁻⁵⁴ in one
    row's residual: the double-double difference is the exact 2⁻⁵⁵ − 2⁻¹⁰⁸ where the rounded
    values see 0."""
    from fractions import Fraction

    from hqp.exact import level_value_difference

    A = np.array([[1.0, 0.0], [0.0, 1.0]])
    lo = np.array([0.5, -np.inf])
    up = np.array([0.5, 3.0])
    a = np.array([0.25, 4.0])
    b = np.array([0.25 + 2.0**-54, 4.0])
    exact = (Fraction(0.25) - Fraction(0.5)) ** 2 - (Fraction(b[0]) - Fraction(0.5)) ** 2
    d = level_value_difference(A, a, b, lo, up)
    assert d == float(exact) and d > 0
    # The criterion can fail: the rounded values are equal.
    w = lambda x: np.array([x[0] - 0.5, x[1] - 3.0])  # noqa: E731
    assert float(w(a) @ w(a)) == float(w(b) @ w(b))


@pytest.mark.filterwarnings("ignore")
def test_the_readings_are_compared_beyond_the_last_place_of_a_level_value(monkeypatch):
    """``scaled`` 1245004519 (fresh seed 1245): the first reading's answer is worse at level 2
    by 1.1e-20 (exact) at a value of 0.22 — both values round to the same double — and bought
    level 3 2.5e-7 *below* its optimum and level 7 3.8e-8 relative below; compared on rounded
    values, levels 0–2 tied and it was kept on osqp, proxqp, daqp and quadprog."""
    import fuzz_cases as F
    from test_narrow_intervals import solved_scaled

    import hqp.level_order as LO

    lexmp, bounds, tasks, answers, exact = solved_scaled(1245004519)
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b

    # The criterion can fail: compared on level values rounded to double, level 7 is missed.
    def rounded(levels, a, b, scale):
        fa, fb = LO.level_values(levels, a), LO.level_values(levels, b)
        for level, u, v in zip(levels, fa, fb, strict=True):
            if abs(u - v) > LO.rounding_band(level, scale):
                return -1 if u < v else 1
        return 0

    monkeypatch.setattr(hqp.refine, "reading_order", rounded)
    # (the second reading also stands by its rows apart, which this variant turns off too)
    monkeypatch.setattr(R, "_second_reading_stands", lambda *a: False)
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == 7


def test_the_second_reading_stands_where_it_leaves_its_rows_apart_outside():
    """Level 0 is ``y₀ = 1``; level 1 is ``y₁ ≤ 0`` and ``y₁ = 1`` (optimum ``y₁ = ½``, the
    inequality row ½ outside). The second reading ``a`` leaves that row outside and is one
    unit in the last place off at level 0 — its rounding — against ``b``, which meets the row
    and level 0 exactly: ``a`` stands. Not when its level-0 miss is beyond its rounding, nor
    when it meets the row it read apart."""
    from hqp.hierarchy import stack

    level0 = stack([hqp.Equality(np.array([[1.0, 0.0]]), np.ones(1))], 2)
    level1 = stack(
        [
            hqp.Inequality(np.array([[0.0, 1.0]]), np.full(1, -np.inf), np.zeros(1)),
            hqp.Equality(np.array([[0.0, 1.0]]), np.ones(1)),
        ],
        2,
    )
    levels = [level0, level1]
    apart = np.array([False, True, False])  # the inequality row of level 1
    b = np.array([1.0, 0.0])
    a = np.array([1.0 + 2.0**-52, 0.5])
    assert R.reading_order(levels, a, b, float(np.linalg.norm(b))) > 0  # b better at level 0
    assert R._reading_compare(levels, a, b, apart) < 0
    # The criterion can fail: a level-0 miss beyond the rounding of ẏ decides for b,
    assert R._reading_compare(levels, np.array([1.0 + 1e-10, 0.5]), b, apart) > 0
    # and so does a second reading that meets the row it read apart.
    assert R._reading_compare(levels, np.array([1.0 + 2.0**-52, 0.0]), b, apart) > 0


@pytest.mark.filterwarnings("ignore")
def test_readings_equal_at_their_rounding_above_the_rows_apart_are_not_decided_there(monkeypatch):
    """``scaled`` 1245004274 (fresh seed 1245): the readings differ in one row of level 5,
    which the 50-digit optimum leaves 5.7e5 units outside and the first reading meets. Levels
    0–4 are at the rounding of ``ẏ`` in both (level 0 differs by 0.0075 of one squared unit
    of it), and they decided for the first: level 5 6e-11, level 8 2.1e-8 relative above their
    optima on every backend and the kernel."""
    lexmp, bounds, tasks, answers, exact = solved_scaled(1245004274, kernel=True)
    for b, x in answers.items():
        assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) is None, b
    # The criterion can fail: with the readings compared on their level values alone, level 8
    # is missed.
    monkeypatch.setattr(R, "_second_reading_stands", lambda *a: False)
    x = hqp.CascadeQP("quadprog").solve(tasks).x
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, x), exact.residuals) == 8
