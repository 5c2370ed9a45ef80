"""The kernel hands answers at the resolution of ẏ to the numpy cascade (docs/numerics.md §5a).

The compiled kernel has no refinement with exact residuals. Where rounding ``ẏ`` moves a row's
value, amplified by the conditioning of the kernel's factorizations, by more than
``hqp.numerics.ROUNDING_HANDOVER`` (a row of norm 1e6 at ‖ẏ‖ = 8e5, or near-singular rows at
‖ẏ‖ = 8e5), its answer is handed to the numpy path, which refines it, and the hand-over is a
counted fallback. Fuzz case ``scaled`` 4242012733 (seed 4242 of the fuzz benchmark): the
kernel's own answer has level 1 at 8.5e-10 for an optimum of 0.
"""

from __future__ import annotations

import warnings

import fuzz_cases as F
import numpy as np
import pytest

import hqp
import hqp.warm

lexmp = pytest.importorskip("lexmp")
pytest.importorskip("numba")


def _solve(seed):
    levels = F.case("scaled", seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return hqp.CascadeQP("quadprog", kernel="numba").solve(F.to_hqp(levels))


def kernel_case(name, seed):
    """Fuzz case ``(name, seed)`` on the kernel: its bounds, the certified 50-digit optimum and
    the kernel's Solution, every level of which meets the optimum."""
    levels = F.case(name, seed)
    bounds = F.to_bounds(levels, F.n_vars(levels))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = hqp.CascadeQP("quadprog", kernel="numba").solve(F.to_hqp(levels))
    exact = lexmp.solve(bounds, [sol.x])
    assert exact.certified
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) is None
    return levels, bounds, exact, sol


def test_an_answer_at_the_resolution_of_the_solution_is_refined_by_the_numpy_path(monkeypatch):
    levels = F.case("scaled", 4242012733)
    bounds = F.to_bounds(levels, F.n_vars(levels))
    sol = _solve(4242012733)
    exact = lexmp.solve(bounds, [sol.x])
    assert exact.certified
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, sol.x), exact.residuals) is None
    assert sol.extras["kernel"] == "fallback"
    assert "resolution" in sol.fallbacks[len(levels)]
    # The criterion can fail: the kernel's own answer misses level 1.
    monkeypatch.setattr(hqp.warm, "ROUNDING_HANDOVER", np.inf)
    own = _solve(4242012733)
    assert own.extras["kernel"] == "numba"
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, own.x), exact.residuals) == 1


def test_rows_of_ordinary_size_stay_on_the_kernel():
    rng = np.random.default_rng(5)
    J = rng.standard_normal((3, 4))
    tasks = [[hqp.Equality(J[:2], np.ones(2))], [hqp.Inequality(J[2:], -np.ones(1), np.ones(1))]]
    sol = hqp.CascadeQP("quadprog", kernel="numba").solve(tasks)
    assert sol.extras["kernel"] == "numba"


def test_an_answer_through_a_near_singular_factorization_is_refined_by_the_numpy_path(
    monkeypatch,
):
    """Fuzz case ``near-singular`` 1226008250: ‖ẏ‖ = 1.1e6 through unit rows whose smallest
    kept direction is ~1e-6 of the largest. Rounding ``ẏ`` alone moves a row by 7.9e-10, below
    the threshold, but the kernel's factorizations amplify it by their conditioning (4.1e5):
    its own answer is 0.012 from the optimum and misses level 3 by 1.9e-8 relative (below).
    The conditioning factor in the hand-over test sends it to the numpy path, which refines.
    (The case this test had, 1226004165, is handed over earlier since the kernel's weighted
    least squares are sorted heaviest row first: its active set is not certified.)"""
    levels, bounds, exact, sol = kernel_case("near-singular", 1226008250)
    assert sol.extras["kernel"] == "fallback"
    assert "conditioning" in sol.fallbacks[len(levels)]
    # The criterion can fail: the rounding alone (conditioning factor left out) keeps the
    # kernel's answer, which misses level 7.
    monkeypatch.setattr(hqp.warm, "ROUNDING_HANDOVER", np.inf)
    own = hqp.CascadeQP("quadprog", kernel="numba").solve(F.to_hqp(levels))
    assert own.extras["kernel"] == "numba"
    assert own.extras["resolution"] / own.extras["conditioning"] < hqp.numerics.ROUNDING_HANDOVER
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, own.x), exact.residuals) == 3


def test_the_kernel_hands_over_exactly_above_its_threshold(monkeypatch):
    """The hand-over test runs inside the kernel call (``hqp._kernel.ROUNDING``, its threshold
    in the structure's float buffer): at a threshold equal to the answer's resolution
    (``hqp._linalg.row_rounding``, uncompiled, times the conditioning factor) the kernel
    answers; one ulp below it the hierarchy is handed over, the message quoting both."""
    from hqp._linalg import row_rounding

    rng = np.random.default_rng(11)
    J = rng.standard_normal((5, 6)) * np.array([[1.0], [3.0], [0.5], [2.0], [1.0]])
    tasks = [
        [hqp.Inequality(J[:2], -np.ones(2), 0.1 * np.ones(2))],
        [hqp.Equality(J[2:4], np.array([1.0, -2.0]))],
        [hqp.Equality(J[4:], np.array([0.5]))],
    ]
    sol = hqp.CascadeQP("quadprog", kernel="numba").solve(tasks)
    assert sol.extras["kernel"] == "numba"
    rounding = row_rounding.py_func(J, sol.x)
    conditioning = sol.extras["conditioning"]
    assert rounding > 0.0 and conditioning > 1.0
    resolution = rounding * conditioning
    assert sol.extras["resolution"] == resolution
    monkeypatch.setattr(hqp.warm, "ROUNDING_HANDOVER", resolution)
    at = hqp.CascadeQP("quadprog", kernel="numba").solve(tasks)
    assert at.extras["kernel"] == "numba"
    np.testing.assert_array_equal(at.x, sol.x)
    monkeypatch.setattr(hqp.warm, "ROUNDING_HANDOVER", np.nextafter(resolution, 0.0))
    below = hqp.CascadeQP("quadprog", kernel="numba").solve(tasks)
    assert below.extras["kernel"] == "fallback"
    message = below.fallbacks[len(tasks)]
    assert f"rounding {rounding:.1e}" in message
    assert f"conditioning {conditioning:.1e}" in message


def _sign_case(light_residual, heavy_slack):
    """One level: a heavy inequality row (norm 1e3) held at its upper bound, and a light
    equality row (norm 1e-5) with the given residual, at x = (1e-3, 0)."""
    from hqp._handover import unreadable_sign
    from hqp._kernel import row_kinds

    J = np.array([[1e3, 0.0], [1e-5, 1e-5]])
    lo, up = np.array([0.0, 0.0]), np.array([1.0, 0.0])
    eq, side = np.array([0, 1], dtype=np.int8), np.array([1, 0], dtype=np.int8)
    x = np.array([1e-3, 0.0])
    w = np.array([heavy_slack, light_residual])
    return unreadable_sign(J, row_kinds(lo, up, eq), side, np.array([0, 2]), x, w,
                           hqp.numerics.SIGN_ROUNDINGS, hqp.warm.DUAL_TOL)  # fmt: skip


def test_a_held_row_whose_slack_is_below_its_rounding_under_a_pull_is_named():
    # the heavy row's rounding is 4 · eps · 1e3 · 1e-3 ≈ 8.9e-16
    assert _sign_case(light_residual=1e-6, heavy_slack=1e-16) == 0
    # can fail: a slack beyond its rounding is a readable sign
    assert _sign_case(light_residual=1e-6, heavy_slack=1e-14) == -1
    # can fail: no residual that pulls (a feasible level's round-off), nothing to read
    assert _sign_case(light_residual=1e-25, heavy_slack=1e-16) == -1


def test_a_row_held_at_a_bound_within_its_rounding_is_refined_by_the_numpy_path():
    """Fuzz case ``scaled`` 2026006841: a level-1 row of norm 1.5e3 pushed against its interval
    by rows of norm 1.3e-5 and 0.5. The kernel held it at its lower bound with slack 2.3e-13,
    within its rounding (2.6e-13): the sign of its multiplier is round-off, the certificate
    accepted it, and the level read 1.9e-11 for the optimum's 8.6e-12 (at the upper bound)
    while level 2 came out 3.7× off. The sign rule sent it to the numpy path; since
    2026-12-25 the kernel's certificate itself refuses that level (its round-off allowance
    exceeds the level's pull, :func:`test_a_certificate_looser_than_the_pull_certifies_nothing`),
    and the rule is checked on its own above."""
    levels, bounds, exact, sol = kernel_case("scaled", 2026006841)
    assert sol.extras["kernel"] == "fallback"
    assert "not certified" in sol.fallbacks[1] or "sign unreadable" in sol.fallbacks[1]


def _pull_level(light_residual):
    """One level of two equality rows at y = (1, 0): a heavy row (norm 1e6) met at its
    target, a light row (norm 1e-4) off its target by ``light_residual``."""
    J = np.array([[1e6, 0.0], [0.0, 1e-4]])
    y = np.array([1.0, 0.0])
    lo = np.array([1e6, -light_residual])
    kind, side = np.zeros(2, dtype=np.int8), np.zeros(2, dtype=np.int8)
    return J, lo, lo.copy(), kind, side, y


def test_the_resolved_pull_is_the_largest_pull_of_a_residual_beyond_rounding():
    from hqp._active_set import _resolved_pull

    J, lo, up, kind, side, y = _pull_level(3e-5)
    assert _resolved_pull(J, lo, up, kind, 0, 2, side, y, 1e-9) == pytest.approx(1e-4 * 3e-5)
    # can fail: a residual within its rounding pulls nothing (inf: it bounds nothing)
    J, lo, up, kind, side, y = _pull_level(0.0)
    assert _resolved_pull(J, lo, up, kind, 0, 2, side, y, 1e-9) == np.inf


def test_a_certificate_looser_than_the_pull_certifies_nothing():
    """``scaled`` 1235004309: a level of rows of norm 1e-4 pulling 3.3e-9, beside rows of norm
    8e5 met at their targets whose rounding made the certificate's tolerance 2.3e-2; it was
    certified with ẏ 1.4e-7 off and the next level 1.2e-7 relative off. A tolerance at or
    above the level's resolved pull certifies nothing (hqp._active_set._certified)."""
    from hqp._active_set import _certified

    J, lo, up, kind, side, y = _pull_level(3e-5)
    none = np.zeros(0, dtype=np.int64)
    tols = np.array([1e-9, 1e-12, hqp.warm.DUAL_TOL, 1e-13, 1e-9, 1e-14])

    def certified(scale):
        return _certified(J, lo, up, kind, 0, 2, y, np.zeros(0), 0.0, scale, none, 0,
                          np.zeros(2), np.zeros(2), np.zeros(0), side,
                          np.zeros(0, dtype=np.int8), tols, False)  # fmt: skip

    pull = 1e-4 * 3e-5
    assert certified(0.5 * pull / hqp.warm.DUAL_TOL)
    assert not certified(2.0 * pull / hqp.warm.DUAL_TOL)  # can fail: the tolerance decides


def test_the_working_set_conditioning_sees_nearly_dependent_held_rows():
    """Held locks whose unit rows are nearly dependent make the working set's solve
    ill-conditioned; the kernel's estimate of it (:func:`hqp._handover.working_set_ratio`)
    is their smallest kept pivot, which the pinned rows' estimate does not see."""
    from hqp._handover import working_set_ratio

    def ratio(second):
        J = np.array([[1.0, 0.0, 0.0], second])
        kind, side = np.array([2], dtype=np.int8), np.zeros(1, dtype=np.int8)
        gidx, gs = np.array([0, 1]), np.array([-1, 1], dtype=np.int8)
        return working_set_ratio(J, kind, 2, 2, side, gidx, 2, gs, np.eye(3), 1e-9)

    assert ratio([1.0, 1e-5, 0.0]) == pytest.approx(1e-5, rel=1e-3)
    assert ratio([0.0, 1.0, 0.0]) == pytest.approx(1.0)  # can fail: independent rows


# Cases of fresh seeds 1234 and 1235 that the kernel alone had wrong (first wrong level), each
# handed to the numpy path now: held rows of multiplier −2.5e-4 against a pull of 2.7e-3
# (1235003975), a certificate 7e6 times looser than the level's pull (1235004309), held rows
# of σ_min 8.8e-6 with the conditioning estimated at 702 (near-singular 1235003771).
KERNEL_CASES = [
    ("scaled", 1235003975, 6), ("scaled", 1235004309, 3), ("near-singular", 1235003771, 5),
    ("scaled", 1234004076, 9), ("scaled", 1234004176, 8), ("scaled", 1234004193, 4),
    ("scaled", 1234004521, 5), ("scaled", 1235004111, 6), ("scaled", 1235004385, 8),
    ("scaled", 1235004571, 4),
]  # fmt: skip


@pytest.mark.parametrize("name, seed, level", KERNEL_CASES)
def test_kernel_answers_it_cannot_certify_to_the_pull_go_to_the_numpy_path(name, seed, level):
    levels, bounds, exact, sol = kernel_case(name, seed)
    assert sol.extras["kernel"] == "fallback"


def test_a_nearly_dependent_working_set_hands_its_answer_over(monkeypatch):
    """``near-singular`` 1235003771: the conditioning now read from the working set puts the
    answer's resolution past the hand-over, where the pinned rows' alone (702, the kernel's
    estimate before 2026-12-25, recorded on this case) left it below."""
    levels, bounds, exact, sol = kernel_case("near-singular", 1235003771)
    reason = sol.fallbacks[len(levels)]
    assert "resolution" in reason
    rounding = float(reason.split("rounding ")[1].split(" ")[0])
    conditioning = float(reason.split("conditioning ")[1].split(" ")[0])
    assert rounding * 702 < hqp.warm.ROUNDING_HANDOVER < rounding * conditioning
    # The criterion can fail: without the hand-over the kernel's own answer misses level 5.
    monkeypatch.setattr(hqp.warm, "ROUNDING_HANDOVER", np.inf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        own = hqp.CascadeQP("quadprog", kernel="numba").solve(F.to_hqp(levels))
    assert own.extras["kernel"] == "numba"
    assert F.first_wrong_level(lexmp.exact_residuals(bounds, own.x), exact.residuals) == 5
