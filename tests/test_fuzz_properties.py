"""Property-based tests (hypothesis, derandomized): every class of issue #8 solved exactly.

Each example draws a class and a seed, builds the hierarchy with ``fuzz_cases`` and solves it
with the independent reference ``lexref`` (strict lexicographic, KKT-certified per level, no
hqp code) and with ``hqp.CascadeQP`` on every installed preferred backend. Properties:

* never raises on valid input;
* every level's ‖w_k‖² within 1e-8 relative or 1e-10 absolute of the reference (cases whose
  reference does not certify itself are discarded with ``assume``);
* the same input twice gives a bit-identical ``x``, and no input array is modified;
* the same problem in another encoding (``lower == upper`` rows inside an Inequality, or split
  into Equality tasks) gives the same level optima.

``derandomize=True`` makes CI deterministic; fresh seeds are drawn by changing nothing but
``HQP_FUZZ_SEED`` (see docs/numerics.md) — the suite must generalise, not memorise.
"""

from __future__ import annotations

import os
import warnings

import fuzz_cases as F
import lexref
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import hqp
from hqp.backends import PREFERRED_BACKENDS

BACKENDS = [b for b in PREFERRED_BACKENDS if b in hqp.available_backends()]
OFFSET = int(os.environ.get("HQP_FUZZ_SEED", "0"))
SETTINGS = settings(
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
seeds = st.integers(min_value=0, max_value=2**31 - 1).map(lambda s: s + OFFSET)


def _solve_all(levels):
    tasks = F.to_hqp(levels)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return {b: hqp.CascadeQP(b).solve(tasks) for b in BACKENDS}


#: Every class is a strict test (2026-12-22): ``scaled`` and ``near-singular`` were
#: ``xfail(strict=False)`` and pass on the fixed seeds and on ``HQP_FUZZ_SEED`` 101, 202, 303,
#: 404. The fuzz benchmark still measures rare wrong levels there (docs/numerics.md §6, "What
#: is left"): a fresh seed may find one, and should. Disagreements with the double-precision
#: reference are settled in 50 digits first (:func:`_settled_in_50_digits`).
@pytest.mark.parametrize("name", list(F.CLASSES))
@settings(SETTINGS, max_examples=12)
@given(seed=seeds)
def test_every_backend_meets_the_reference_on_every_level(name, seed):
    levels = F.case(name, seed)
    bounds = F.to_bounds(levels, F.n_vars(levels))
    ref = lexref.solve(bounds)
    assume(ref.certified)
    solutions = _solve_all(levels)
    for backend, sol in solutions.items():
        got = sol.residuals
        k = F.first_wrong_level(got, ref.residuals)
        if k is not None:
            ref, got = _settled_in_50_digits(bounds, ref, sol, solutions)
            k = F.first_wrong_level(got, ref.residuals)
        assert k is None, (
            f"{name}/{seed} on {backend}: level {k} ‖w‖² = {got[k]!r}, "
            f"reference {ref.residuals[k]!r} (status {sol.status}, fallbacks {sol.fallbacks})"
        )


def _settled_in_50_digits(bounds, ref, sol, solutions):
    """Where hqp and the double-precision reference disagree, the 50-digit solve settles it
    (tests/lexmp.py: an independent lexicographic solve, KKT-certified in 50 digits; on
    near-singular stacks the reference itself is 1e-8 … 6e-8 off the exact optimum,
    docs/numerics.md §6), and the answer is evaluated exactly (its ``residuals`` are double:
    a row of norm 1.6e6 at ‖ẏ‖ = 2.8e5 read 1.4e-9 for 5.6e-11). Without mpmath, or if it
    does not certify, the reference stands. Returns ``(reference, the answer's ‖w_k‖²)``."""
    try:
        import lexmp
    except ImportError:
        return ref, sol.residuals
    exact = lexmp.solve(bounds, [s.x for s in solutions.values()])
    if not exact.certified:
        return ref, sol.residuals
    return exact, lexmp.exact_residuals(bounds, sol.x)


@settings(SETTINGS, max_examples=15)
@given(name=st.sampled_from(list(F.CLASSES)), seed=seeds)
def test_same_input_twice_gives_a_bit_identical_x_and_inputs_are_untouched(name, seed):
    levels = F.case(name, seed)
    before = [[tuple(np.copy(a) for a in t[1:]) for t in tasks] for tasks in levels]
    tasks = F.to_hqp(levels)
    arrays = [np.copy(t.J) for level in tasks for t in level]
    for backend in BACKENDS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            x1 = hqp.CascadeQP(backend).solve(tasks).x
            x2 = hqp.CascadeQP(backend).solve(tasks).x
        assert np.array_equal(x1, x2), f"{backend}: max |Δx| = {np.abs(x1 - x2).max()}"
    for spec, saved in zip(levels, before, strict=True):
        for t, arrays_before in zip(spec, saved, strict=True):
            for a, b in zip(t[1:], arrays_before, strict=True):
                assert np.array_equal(a, b)
    assert all(
        np.array_equal(t.J, a)
        for t, a in zip([t for level in tasks for t in level], arrays, strict=True)
    )


def _split_equal_rows(levels):
    """The same hierarchy with every ``lower == upper`` row of an Inequality as an Equality."""
    out = []
    for tasks in levels:
        level = []
        for t in tasks:
            if t[0] == "in":
                eq = t[2] == t[3]
                if eq.any():
                    level.append(("eq", t[1][eq], t[2][eq]))
                if (~eq).any():
                    level.append(("in", t[1][~eq], t[2][~eq], t[3][~eq]))
            else:
                level.append(t)
        out.append(level)
    return out


@settings(SETTINGS, max_examples=15)
@given(seed=seeds)
def test_lower_equals_upper_rows_give_the_same_optima_as_equality_tasks(seed):
    levels = F.case("lower==upper", seed)
    plain, split = _solve_all(levels), _solve_all(_split_equal_rows(levels))
    for backend in BACKENDS:
        # row order within a level differs between the encodings, ‖w_k‖² does not
        k = F.first_wrong_level(plain[backend].residuals, split[backend].residuals)
        assert k is None, f"{backend}: level {k} differs between the two encodings"


def test_the_exactness_criterion_flags_a_solution_1e4_off():
    """The property above can fail: the same check rejects a slightly perturbed optimum
    (an equality stack met exactly; ẏ off by 1e-4 makes a level's ‖w‖² ~1e-8 > 1e-10)."""
    levels = F.case("equality", 3)
    ref = lexref.solve(F.to_bounds(levels, F.n_vars(levels)))
    assert ref.certified
    bounds = F.to_bounds(levels, F.n_vars(levels))
    x = ref.x + 1e-4
    off = [float(np.sum((A @ x - np.clip(A @ x, lo, hi)) ** 2)) for A, lo, hi in bounds]
    assert F.first_wrong_level(off, ref.residuals) is not None


def test_the_fuzz_benchmark_outside_a_checkout_stops_with_a_clear_message(monkeypatch, tmp_path):
    """An installed package has no tests/: the fuzz benchmark says so instead of an ImportError
    (and finds the reference again through HQP_FUZZ_TESTS)."""
    from hqp.bench import fuzz

    monkeypatch.setattr(fuzz, "TESTS", tmp_path / "tests")
    monkeypatch.delenv("HQP_FUZZ_TESTS", raising=False)
    with pytest.raises(fuzz.NoCheckout, match="checkout"):
        fuzz.tests_dir()
    here = os.path.dirname(os.path.abspath(__file__))
    monkeypatch.setenv("HQP_FUZZ_TESTS", here)
    assert str(fuzz.tests_dir()) == here


class _Exact:
    """A stand-in for tests/lexmp.py: the 50-digit optimum of a two-level case whose level 0
    its correctly rounded double misses by 60× the criterion (``6e-9`` against ``0``)."""

    def __init__(self, rounded):
        self.rounded = rounded

    def solve(self, bounds, guesses=()):
        from types import SimpleNamespace

        return SimpleNamespace(certified=True, residuals=[0.0, 1.0], x=None)

    def exact_residuals(self, bounds, x):
        return self.rounded if x is None else x  # the tests pass residuals for x


@pytest.mark.parametrize(
    "rounded, got, outcome",
    [
        ([6e-9, 1.0], [5e-9, 1.0], "unrepresentable"),  # nearer than the rounded optimum
        ([6e-9, 1.0], [7e-9, 1.0], "wrong"),  # farther than it
        ([6e-9, 1.0], [0.0, 3.0], "unrepresentable"),  # meets level 0 where it cannot
        ([6e-9, 1.0], [0.0, 1.0], "exact"),
        ([0.0, 1.0], [5e-9, 1.0], "wrong"),  # the rounded optimum meets the criterion
    ],
)
def test_the_fuzz_benchmark_excuses_only_levels_double_precision_cannot_meet(
    monkeypatch, rounded, got, outcome
):
    """A solver is *unrepresentable* (neither exact nor wrong) only where the exact optimum
    rounded to double misses the criterion too, and it is no farther than that point."""
    from hqp.bench import fuzz

    monkeypatch.setattr(fuzz, "_lexmp", lambda: _Exact(rounded))
    row = {"outcome": "wrong", "first_wrong": 0, "judged_by": "lexref", "note": ""}
    fuzz._settle(F, [], [row], [got])
    assert row["outcome"] == outcome
    assert row["judged_by"].startswith("lexmp")
    assert ("rounded optimum" in row["note"]) == (rounded[0] != 0.0 and outcome != "exact")
