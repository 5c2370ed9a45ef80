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
    # The criterion can fail: solved as it is, components come back infinite.
    monkeypatch.setattr(hqp.bound_scale, "BOUND_RESCALE_LIMIT", np.inf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        raw = hqp.CascadeQP("quadprog").solve(tasks)
    assert not np.all(np.isfinite(raw.x))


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
