"""Bounds near the range of doubles are solved at a power-of-two scale (hqp/bound_scale.py).

The hierarchy recorded from the runaway mission q10-large on ``cascade-exact`` (bounds up to
1.6e280 on rows of norm 1, tests/data/runaway_bounds_1e280.npz): its optimum is representable
(‖ẏ‖ ~ 1.6e280) but the squares the solve forms are not, and ``inf`` components came back with
no word in the Solution; the simulation then stopped on a non-finite command.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import fuzz_cases as F
import numpy as np
import pytest

import hqp
import hqp.bound_scale
from hqp.bound_scale import bound_scale, scaled, unscaled

DATA = Path(__file__).parent / "data" / "runaway_bounds_1e280.npz"


def _recorded():
    """The recorded levels, and their bounds as (A, lower, upper) per level."""
    arrays = np.load(DATA)
    keys = sorted({k.rsplit("_", 1)[0] for k in arrays.files})
    levels: dict[int, list] = {}
    for key in keys:
        k, _, kind = key.split("_")
        J, lo, up = (arrays[f"{key}_{part}"] for part in ("J", "lower", "upper"))
        task = hqp.Equality(J, lo) if kind == "Equality" else hqp.Inequality(J, lo, up)
        levels.setdefault(int(k), []).append(task)
    tasks = [levels[k] for k in sorted(levels)]
    bounds = [
        (np.vstack([t.J for t in lv]), np.concatenate([t.lower for t in lv]),
         np.concatenate([t.upper for t in lv]))
        for lv in tasks
    ]  # fmt: skip
    return tasks, bounds


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
def test_bounds_of_1e280_are_solved_to_the_optimum_at_a_power_of_two_scale(kernel, monkeypatch):
    """Judged in 50 digits on the same hierarchy with its bounds times 2^-931 (exact) against
    ``ẏ`` times 2^-931: the optimum is positively homogeneous in the bounds."""
    lexmp = pytest.importorskip("lexmp")
    if kernel == "numba":
        pytest.importorskip("numba")
    tasks, bounds = _recorded()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = hqp.CascadeQP("quadprog", kernel=kernel).solve(tasks)
    assert np.all(np.isfinite(sol.x))
    factor = sol.extras["bounds_scaled_by"]
    assert factor == 2.0**-931
    small = [(A, factor * lo, factor * up) for A, lo, up in bounds]
    exact = lexmp.solve(small, [factor * sol.x])
    assert exact.certified
    got = lexmp.exact_residuals(small, factor * sol.x)
    assert F.first_wrong_level(got, exact.residuals) is None
    # The criterion can fail: solved as it is, components come back infinite (before the
    # working-set refinement of hqp.lsi) or level 3 at 0.014 for an optimum of 2e-101 (since).
    monkeypatch.setattr(hqp.bound_scale, "BOUND_RESCALE_LIMIT", np.inf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        raw = hqp.CascadeQP("quadprog").solve(tasks)
    if np.all(np.isfinite(raw.x)):
        at_scale = lexmp.exact_residuals(small, factor * raw.x)
        assert F.first_wrong_level(at_scale, exact.residuals) is not None


def test_ordinary_bounds_are_solved_as_they_are():
    level = [hqp.Inequality(np.eye(2), lower=[-1e77, -np.inf], upper=[2.0, 3.0])]
    assert bound_scale([level]) == 1.0  # 1e77 < 2^256
    assert bound_scale([[hqp.Equality(np.eye(1), [3e77])]]) == 2.0**-258
    assert bound_scale([["not a task"]]) == 1.0  # validation says what is wrong, not this


def test_scaling_is_exact_and_undone():
    tasks = [[hqp.Inequality(np.eye(2), lower=[1e300, -np.inf], upper=[np.inf, 5e299])]]
    factor = bound_scale(tasks)
    back = scaled(scaled(tasks, factor), 1 / factor)[0][0]
    assert np.array_equal(back.lower, tasks[0][0].lower)
    assert np.array_equal(back.upper, tasks[0][0].upper)
    sol = hqp.CascadeQP("quadprog").solve(scaled(tasks, factor))
    assert np.array_equal(unscaled(sol, factor).x, sol.x / factor)


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
def test_a_finite_answer_beyond_the_limit_is_solved_at_scale_too(kernel, monkeypatch):
    """Bounds of 1e200 (an equality level, then an inequality one, random rows): the answer is
    finite but its squares are not, and solved as it is it came back O(1) wrong, silently.
    Judged against the double reference ``lexref`` on the bounds times 2^-700 (exact)."""
    lexref = pytest.importorskip("lexref")
    if kernel == "numba":
        pytest.importorskip("numba")
    rng = np.random.default_rng(20261225)
    J1, J2 = rng.standard_normal((2, 4)), rng.standard_normal((3, 4))
    t1, t2 = 1e200 * rng.standard_normal(2), 1e200 * rng.standard_normal(3)
    tasks = [[hqp.Equality(J1, t1)], [hqp.Inequality(J2, t2 - 1e199, t2 + 1e199)]]
    small = 2.0**-700
    ref = lexref.solve(
        [(J1, small * t1, small * t1), (J2, small * (t2 - 1e199), small * (t2 + 1e199))]
    )
    assert ref.certified
    want = ref.x / small
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = hqp.CascadeQP("quadprog", kernel=kernel).solve(tasks)
    assert sol.extras["bounds_scaled_by"] == bound_scale(tasks) < 1.0
    assert np.allclose(sol.x, want, rtol=1e-12, atol=0)
    # The criterion can fail: solved as it is, the answer is finite and wrong.
    monkeypatch.setattr(hqp.bound_scale, "BOUND_RESCALE_LIMIT", np.inf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        raw = hqp.CascadeQP("quadprog", kernel=kernel).solve(tasks)
    assert np.all(np.isfinite(raw.x)) and not np.allclose(raw.x, want, rtol=1e-3, atol=0)


def _random_huge(rng, magnitude):
    """2–4 levels of equality or interval rows on 3–7 variables, row norms 1e-3…1e3, targets
    of size ``magnitude``: as tasks, and as (A, lower, upper) per level."""
    n = int(rng.integers(3, 8))
    tasks, bounds = [], []
    for _ in range(int(rng.integers(2, 5))):
        m = int(rng.integers(1, 4))
        J = rng.standard_normal((m, n)) * 10.0 ** rng.uniform(-3, 3, size=(m, 1))
        t = magnitude * rng.standard_normal(m)
        if rng.random() < 0.5:
            tasks.append([hqp.Equality(J, t)])
            bounds.append((J, t, t))
        else:
            lo, up = t - 0.1 * np.abs(t), t + 0.1 * np.abs(t)
            tasks.append([hqp.Inequality(J, lo, up)])
            bounds.append((J, lo, up))
    return tasks, bounds


@pytest.mark.parametrize("kernel", ["numpy", "numba"])
def test_bounds_up_to_1e305_never_raise_and_meet_the_reference_at_scale(kernel):
    """Random hierarchies with bounds of 1e250…1e305: solved as they were, 12 of 360 raised
    scipy's ``ValueError`` from the numpy path's refinement (its exact residuals overflow),
    the kernel's hand-over to it included; of these 24, two on the numpy path. Each level is
    judged exactly at the solver's scale against ``lexref`` on the bounds times that power
    of two."""
    lexref = pytest.importorskip("lexref")
    lexmp = pytest.importorskip("lexmp")
    if kernel == "numba":
        pytest.importorskip("numba")
    rng = np.random.default_rng(305)
    for magnitude in (1e250, 1e280, 1e300, 1e305):
        for _ in range(6):
            tasks, bounds = _random_huge(rng, magnitude)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                sol = hqp.CascadeQP("quadprog", kernel=kernel).solve(tasks)
            factor = sol.extras["bounds_scaled_by"]
            small = [(A, factor * lo, factor * up) for A, lo, up in bounds]
            ref = lexref.solve(small)
            assert ref.certified
            want = lexmp.exact_residuals(small, ref.x)
            got = lexmp.exact_residuals(small, factor * sol.x)
            assert F.first_wrong_level(got, want) is None, (magnitude, tasks)
