"""The 50-digit lexicographic solve (tests/lexmp.py) and what it settled (docs/numerics.md §6).

``lexmp`` is the judge where the double-precision reference and hqp disagree, so it is tested
on its own: a hierarchy whose optimum is known by hand, the definition's rank on rows that are
dependent only to round-off, and agreement with ``lexref`` where that one is right. Then the
fuzz cases of the 10 000-case run where every backend missed ``lexref`` at the same level: the
50-digit optimum certifies itself there, and every backend meets it — the reference was off.
"""

from __future__ import annotations

import warnings

import fuzz_cases as F
import lexref
import numpy as np
import pytest

import hqp
from hqp.backends import PREFERRED_BACKENDS

lexmp = pytest.importorskip("lexmp")
BACKENDS = [b for b in PREFERRED_BACKENDS if b in hqp.available_backends()]


#: x₀ ≤ 1; then x₀ = 2, x₁ = 1; then x₀ + x₁ = 5; then x₁ ≥ 3 (optima 0, 1, 9, 4 at (1, 1)).
TWO_VARIABLES_BY_HAND = [
    (np.array([[1.0, 0.0]]), np.array([-np.inf]), np.array([1.0])),
    (np.eye(2), np.array([2.0, 1.0]), np.array([2.0, 1.0])),
    (np.array([[1.0, 1.0]]), np.array([5.0]), np.array([5.0])),
    (np.array([[0.0, 1.0]]), np.array([3.0]), np.array([np.inf])),
]
#: 0 ≤ x ≤ 1 (locks); x₀ + x₁ = 3; x₀ − x₁ = 1 (optima 0, 1, 1).
LOCK_RELEASED_BY_HAND = [
    (np.eye(2), np.zeros(2), np.ones(2)),
    (np.array([[1.0, 1.0]]), np.array([3.0]), np.array([3.0])),
    (np.array([[1.0, -1.0]]), np.array([1.0]), np.array([1.0])),
]


def _bounds(name, seed):
    levels = F.case(name, seed)
    return F.to_bounds(levels, F.n_vars(levels))


def _every_backend_meets(tasks, bounds, exact) -> None:
    """Every backend's answer meets every level of the 50-digit optimum ``exact``."""
    for backend in BACKENDS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sol = hqp.CascadeQP(backend).solve(tasks)
        got = lexmp.exact_residuals(bounds, sol.x)
        assert F.first_wrong_level(got, exact.residuals) is None, backend


def test_a_two_variable_hierarchy_by_hand():
    """x₀ ≤ 1; then x₀ = 2, x₁ = 1 (x₀ held at its bound: ‖w‖² = 1); then x₀ + x₁ = 5, with
    nothing left free (‖w‖² = (2 − 5)² = 9); then x₁ ≥ 3, against the pinned x₁ = 1 (4)."""
    levels = TWO_VARIABLES_BY_HAND
    exact = lexmp.solve(levels)
    assert exact.certified
    assert exact.residuals == [0.0, 1.0, 9.0, 4.0]
    assert np.array_equal(exact.x, [1.0, 1.0])


def test_a_lock_held_by_a_lower_level_and_released_where_it_does_not_bind():
    """Level 0: 0 ≤ x₀ ≤ 1 and 0 ≤ x₁ ≤ 1 (met, so locks); level 1: x₀ + x₁ = 3 wants both at
    their upper bounds (‖w‖² = 1); level 2: x₀ − x₁ = 1 has no freedom left (‖w‖² = 1)."""
    levels = LOCK_RELEASED_BY_HAND
    exact = lexmp.solve(levels)
    assert exact.certified
    assert exact.residuals == [0.0, 1.0, 1.0]


def test_rows_dependent_to_round_off_follow_the_definitions_rank():
    """A row that is a combination of higher rows computed in double is, in 50 digits, 1e-17
    off their span: met exactly there, its level would be 0. By the definition's rank (§4) it
    is dependent, and its conflict stays (‖w‖² 1.93, as lexref and hqp)."""
    bounds = _bounds("rank-deficient", 31000126)
    exact = lexmp.solve(bounds)
    ref = lexref.solve(bounds)
    assert exact.certified and ref.certified
    assert F.first_wrong_level(ref.residuals, exact.residuals) is None
    assert exact.residuals[2] > 1.0


@pytest.mark.parametrize(
    "name, seed",
    [("infeasible", 31000145), ("infeasible", 31000129), ("mixed", 31000137), ("tiny", 9)],
)
def test_agrees_with_the_reference_where_both_certify(name, seed):
    bounds = _bounds(name, seed)
    exact, ref = lexmp.solve(bounds), lexref.solve(bounds)
    assert exact.certified and ref.certified
    assert F.first_wrong_level(ref.residuals, exact.residuals) is None


@pytest.mark.parametrize(
    "name, seed, level",
    [
        ("near-singular", 2026006334, 6),
        ("scaled", 2026006375, 5),
        ("near-singular", 5000051, 4),
        ("scaled", 5000144, 3),
    ],
)
def test_where_the_reference_is_off_every_backend_meets_the_50_digit_optimum(name, seed, level):
    """Cases of the 10 000-case run (and of seed 5) wrong on every backend at the same level:
    the reference's own point, evaluated exactly, misses the certified 50-digit optimum there,
    and every backend's answer (evaluated exactly) meets it."""
    bounds = _bounds(name, seed)
    exact = lexmp.solve(bounds)
    assert exact.certified
    ref = lexref.solve(bounds)
    at_ref = lexmp.exact_residuals(bounds, ref.x)
    assert F.first_wrong_level(at_ref, exact.residuals) == level
    tasks = F.to_hqp(F.case(name, seed))
    _every_backend_meets(tasks, bounds, exact)


def test_a_level_whose_guessed_structures_cycle_is_solved_by_the_primal_fallback():
    """``scaled`` 2812008482 (fuzz seed 2812), wrong on every backend at level 6 against
    ``lexref``: at level 4 a row of norm 1.4e3 with an interval 6.8e-4 wide (unit) is held at
    its lower bound with a multiplier that wants it inside; released there, the primal-dual
    jump puts it beyond its upper bound, holds the locks it moved, and comes back (cycling),
    from every guessed structure. The primal active set (:func:`lexmp._primal_level`: steps
    stopped at the first lock or breakpoint) certifies levels 4 and 5, and the whole case:
    the reference's own point is 1.7e-8 relative high at level 6 (its level 4, 2.3e-12
    relative high, left level 5 4.6e-10 low), and every backend meets the 50-digit optimum."""
    bounds = _bounds("scaled", 2812008482)
    exact = lexmp.solve(bounds)
    assert exact.certified
    # level 4 by the fallback (level 5 too, before the sign-correct multipliers of dependent
    # held rows: since those, a guessed structure certifies it)
    assert exact.info["levels"][4][0] == "primal"
    ref = lexref.solve(bounds)
    assert ref.certified  # lexref's own certificate accepts its point
    at_ref = lexmp.exact_residuals(bounds, ref.x)
    assert F.first_wrong_level(at_ref, exact.residuals) == 6
    tasks = F.to_hqp(F.case("scaled", 2812008482))
    _every_backend_meets(tasks, bounds, exact)


def test_the_primal_fallback_is_needed_there():
    """The can-fail side of the test above: without the fallback, no guessed structure
    certifies level 4 of ``scaled`` 2812008482."""
    bounds = _bounds("scaled", 2812008482)
    real = lexmp._primal_level
    try:
        lexmp._primal_level = lambda level, locks: (locks.x0, False, 0)
        exact = lexmp.solve(bounds)
    finally:
        lexmp._primal_level = real
    assert not exact.certified
    assert exact.info["failed_level"] == 4


@pytest.mark.parametrize(
    "name, seed", [("scaled", 2812008482), ("infeasible", 31000145), ("mixed", 31000137)]
)
def test_the_primal_fallback_alone_finds_the_same_optima(name, seed, monkeypatch):
    """Every level by the primal active set alone (no guessed structure certifies): the same
    level optima as the guesses where they certify, every level certified."""
    bounds = _bounds(name, seed)
    usual = lexmp.solve(bounds)
    monkeypatch.setattr(lexmp, "_level", lambda level, locks, held, seg: (locks.x0, False, 0))
    primal = lexmp.solve(bounds)
    assert usual.certified and primal.certified
    assert all(how[0] == "primal" for how in primal.info["levels"])
    assert F.first_wrong_level(primal.residuals, usual.residuals) is None


def test_the_primal_fallback_alone_on_the_hierarchies_by_hand(monkeypatch):
    """The two hierarchies whose optima are known by hand (above), every level primal."""
    monkeypatch.setattr(lexmp, "_level", lambda level, locks, held, seg: (locks.x0, False, 0))
    levels = TWO_VARIABLES_BY_HAND
    exact = lexmp.solve(levels)
    assert exact.certified and exact.residuals == [0.0, 1.0, 9.0, 4.0]
    levels = LOCK_RELEASED_BY_HAND
    exact = lexmp.solve(levels)
    assert exact.certified and exact.residuals == [0.0, 1.0, 1.0]


def test_the_50_digit_point_is_the_minimum_norm_optimum():
    """The definition's last level minimises ‖x‖² over the optimal set: x₀ + x₁ = 2 leaves a
    line of optima, and the point is (1, 1). (Here the level's own iteration, which moves
    only along what its rows see, ends there too; the case below is where it does not.)"""
    levels = [(np.array([[1.0, 1.0]]), np.array([2.0]), np.array([2.0]))]
    exact = lexmp.solve(levels)
    assert exact.certified and exact.residuals == [0.0]
    assert np.array_equal(exact.x, [1.0, 1.0])


def test_every_backend_returns_the_rounded_minimum_norm_optimum_beyond_double_precision(
    monkeypatch,
):
    """``scaled`` 2213006724: no double meets level 5 to the criterion (a row of norm 2.7e6 at
    ‖ẏ‖ = 5.7e6). Every backend's refined answer is the 50-digit minimum-norm optimum rounded
    to double, to the bit; the last level's own optimum (‖x‖ = 6.5e6, before the final level)
    rounds elsewhere, and the benchmark had judged the backends against it. The search among
    the neighbouring doubles (hqp/last_place.py) then moves one component 6 units: level 5
    4× lower than at the rounded optimum, no level worse beyond a tie."""
    import hqp.cascade
    from hqp.hierarchy import stack
    from hqp.level_order import better_nowhere_worse, level_values

    bounds = _bounds("scaled", 2213006724)
    exact = lexmp.solve(bounds)
    assert exact.certified and exact.info["minimum_norm"] is not None
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, exact.x), exact.residuals) == 5
    tasks = F.to_hqp(F.case("scaled", 2213006724))
    stacked = [stack(level, exact.x.size) for level in tasks]
    scale = float(np.linalg.norm(exact.x))
    searched = {}
    for backend in BACKENDS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            searched[backend] = hqp.CascadeQP(backend).solve(tasks).x
            with monkeypatch.context() as mp:
                mp.setattr(hqp.cascade, "search_last_places", lambda levels, x: x)
                sol = hqp.CascadeQP(backend).solve(tasks)
        assert np.array_equal(sol.x, exact.x), backend
    f_rounded = level_values(stacked, exact.x)
    for backend, x in searched.items():
        assert better_nowhere_worse(stacked, level_values(stacked, x), f_rounded, scale), backend


def test_a_degenerate_vertex_is_certified_by_a_sign_correct_multiplier(monkeypatch):
    """``near-singular`` 2712008141, level 7: four locks through the optimum in a free space of
    three directions. The basic multipliers of the dependent held rows have a wrong sign where
    a sign-correct combination exists; releasing that lock left the vertex, and the 50-digit
    solve certified nothing (every backend then counted wrong against lexref alone). With a
    non-negative least squares on dependent held rows it certifies, the reference's point
    (evaluated exactly) misses level 7 by 1.1e-7 relative, and every backend meets it."""
    bounds = _bounds("near-singular", 2712008141)
    exact = lexmp.solve(bounds)
    assert exact.certified
    ref = lexref.solve(bounds)
    assert ref.certified  # certified in double, and off: its levels 0-5 violated by round-off
    at_ref = lexmp.exact_residuals(bounds, ref.x)
    assert F.first_wrong_level(at_ref, exact.residuals) == 7
    tasks = F.to_hqp(F.case("near-singular", 2712008141))
    _every_backend_meets(tasks, bounds, exact)
    # the rule before: the basic multipliers only (and no primal fallback, which certifies
    # level 7 from the feasible start as well)
    monkeypatch.setattr(lexmp, "_signed_multipliers", lambda *args: None)
    monkeypatch.setattr(lexmp, "_primal_level", lambda level, locks: (locks.x0, False, 0))
    assert not lexmp.solve(bounds).certified


def test_sign_correct_multipliers_of_a_degenerate_vertex():
    """Three locks ``r·x ≤ 0`` through the origin of the plane, ``a = (1, 0)``, ``m = (0, 1)``,
    ``e = 0.999 · (−0.6, 0.8)`` (shorter, so that the pivots are ``a, m``), and
    ``∇f = (0.6, −2)``: the basic multipliers on ``a, m`` give ``a`` the wrong sign (+0.6 at
    an upper bound); ``−∇f`` lies in the cone of ``m`` and ``e``, and the non-negative least
    squares finds that combination (``λ_a = 0``)."""
    mp = pytest.importorskip("mpmath")
    with mp.workdps(lexmp.DIGITS):
        e = [mp.mpf("-0.5994"), mp.mpf("0.7992")]
        H = np.array([[mp.mpf(1), mp.mpf(0)], [mp.mpf(0), mp.mpf(1)], e], dtype=object)
        g = np.array([mp.mpf("0.6"), mp.mpf(-2)], dtype=object)
        Q, R, perm, r = lexmp._qrp(H.T, lexmp.SEMANTIC_RANK_TOL)
        assert r == 2 and list(perm[:2]) == [0, 1]  # the pivots a, m: dependent rows held
        held = {0: -1, 1: -1, 2: -1}
        qr = (Q, R, perm, r, [0, 1, 2])
        basic, _ = lexmp._multipliers(qr, g, lexmp._zeros(2, 0))
        assert basic[0] > 0  # the wrong sign at an upper bound
        assert lexmp._wrong_sign(held, basic, mp.mpf(1)) == 0
        lam = lexmp._signed_multipliers(qr, g, held, 3, mp.mpf(1))
        assert lam is not None and all(v <= 0 for v in lam.values())
        assert abs(lam[0]) < mp.mpf(10) ** -40
        residual = g - sum((lam[i] * H[i] for i in range(3)), lexmp._zeros(2))
        assert lexmp._norm(residual) < mp.mpf(10) ** -40


def _three_locks_at_the_origin():
    """Locks ``x₀ ≤ 0``, ``x₁ ≤ 0`` and ``e·x ≤ 1`` (``e = (−0.6, 0.8)``, unit rows) in the
    plane, and a level ``x = (−0.3, 1)``: ∇f = (0.6, −2) at the origin, the optimum
    (−0.3, 0) with f = 1 (``e·x = 0.18``: inside)."""
    mp = pytest.importorskip("mpmath")
    rows = np.array([[1, 0], [0, 1], [mp.mpf("-0.6"), mp.mpf("0.8")]], dtype=object)
    rows = np.vectorize(mp.mpf, otypes=[object])(rows)
    n_inf = mp.mpf("-inf")
    locks = lexmp._Locks(
        rows, [n_inf] * 3, [mp.mpf(0), mp.mpf(0), mp.mpf(1)], lexmp._zeros(2), lexmp._eye(2)
    )
    level = lexmp._unit_level(np.eye(2), np.array([-0.3, 1.0]), np.array([-0.3, 1.0]))
    return level, locks


def _value(level, x):
    return sum(
        level.d2[i] * lexmp._dist(level.rows[i] @ x, level.lo[i], level.hi[i]) ** 2
        for i in range(len(level.d2))
    )


def test_a_held_lock_the_solve_leaves_inside_its_interval_carries_no_multiplier(monkeypatch):
    """A guess holding all three locks at their upper bound: two directions impose ``x₀ = 0``
    and ``x₁ = 0`` and leave ``e·x = 0``, one inside its bound. The sign-correct multipliers
    of a degenerate vertex (above) would lean on ``e`` (−∇f is in the cone of ``x₁`` and
    ``e``) and certify the origin, f = 1.09, where (−0.3, 0) is feasible with f = 1. The lock
    is released, and the level ends at the optimum (fuzz ``scaled`` 1235004547, level 10:
    the certified value was 3.84e7, 3.26e7 is feasible and every backend had it)."""
    mp = pytest.importorskip("mpmath")
    with mp.workdps(lexmp.DIGITS):
        level, locks = _three_locks_at_the_origin()
        held, seg = {0: -1, 1: -1, 2: -1}, [-1, 1]
        x, ok, _ = lexmp._level(level, locks, dict(held), list(seg))
        assert ok and abs(_value(level, x) - 1) < mp.mpf(10) ** -40
        assert abs(x[0] - mp.mpf(-0.3)) < mp.mpf(10) ** -40 and abs(x[1]) < mp.mpf(10) ** -40
        # without the release: the origin is certified
        monkeypatch.setattr(lexmp, "_release_off_bound", lambda *args: False)
        x, ok, _ = lexmp._level(level, locks, dict(held), list(seg))
        assert ok and lexmp._norm(x) < mp.mpf(10) ** -40 and _value(level, x) > 1


def test_the_fuzz_case_where_the_reference_certified_a_point_that_is_not_optimal():
    """``scaled`` 1235004547: every backend meets the corrected reference (level 10 at
    3.2639e7; the wrong certificate said 3.8413e7, and every backend was counted wrong)."""
    bounds = _bounds("scaled", 1235004547)
    exact = lexmp.solve(bounds)
    assert exact.certified
    _every_backend_meets(F.to_hqp(F.case("scaled", 1235004547)), bounds, exact)
