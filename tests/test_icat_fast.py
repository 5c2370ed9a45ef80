"""FastICAT (hqp/icat_fast.py) against the faithful iCAT (hqp/icat.py) and docs/icat.md.

The fast path replaces each SVD of a symmetric positive semi-definite matrix by an
eigendecomposition and compiles the step; it must give the same ẏ to ``ICAT_FAST_TOL``
(relative to ``1 + ‖ẏ‖∞``): round-off, not a different formula.
"""

from __future__ import annotations

import numpy as np
import pytest
import references as R
from hqp.bench.stack_speed import uvms_like_stack

import hqp
from hqp.icat_fast import FastICAT

ICAT_FAST_TOL = 1e-12


def with_activations(levels, rng):
    """The same rows with activations in [0, 1] (some rows fully off, some in transition)."""
    out = []
    for level in levels:
        tasks = []
        for t in level:
            a = rng.choice([0.0, 0.3, 1.0], t.m) if rng.random() < 0.5 else rng.uniform(0, 1, t.m)
            if isinstance(t, hqp.Equality):
                tasks.append(hqp.Equality(t.J, t.target, activation=a))
            else:
                tasks.append(hqp.Inequality(t.J, t.lower, t.upper, activation=a))
        out.append(tasks)
    return out


def assert_same_step(levels):
    ref, got = hqp.ICAT().solve(levels), FastICAT().solve(levels)
    scale = 1.0 + np.abs(ref.x).max()
    assert np.abs(got.x - ref.x).max() <= ICAT_FAST_TOL * scale
    np.testing.assert_allclose(got.extras["Q"], ref.extras["Q"], atol=ICAT_FAST_TOL * scale)
    for a, b in zip(got.slacks, ref.slacks, strict=True):
        np.testing.assert_allclose(a, b, atol=ICAT_FAST_TOL * scale)
    assert got.extras["kernel"] == "numba"


@pytest.mark.parametrize("seed", range(20))
def test_fast_icat_gives_the_reference_step_on_uvms_like_stacks(seed):
    rng = np.random.default_rng(seed)
    assert_same_step(with_activations(uvms_like_stack(seed), rng))


@pytest.mark.parametrize("kind", ("projected", "dependent", "conflict", "empty-null", "all"))
def test_fast_icat_gives_the_reference_step_on_rank_deficient_stacks(kind):
    stack = R.rank_deficient_equality_stack(0, kind)
    assert_same_step([[hqp.Equality(J, b)] for J, b in stack])


def test_fast_icat_matches_the_spec_transcription():
    """docs/icat.md written out literally (tests/references.py), one task after another."""
    rng = np.random.default_rng(4)
    levels = with_activations(uvms_like_stack(4), rng)
    n = 13
    Q, rho = np.eye(n), np.zeros(n)
    for level in levels:
        (t,) = level
        Q, rho = R.spec_icat_task(t.activation, t.J, Q, rho, t.reference, *t.icat)
    Q, rho = R.spec_icat_task(np.ones(n), np.eye(n), Q, rho, np.zeros(n), *hqp.DEFAULT_ICAT_PARAMS)
    got = FastICAT().solve(levels).x
    assert np.abs(got - rho).max() <= 1e-10 * (1 + np.abs(rho).max())


def test_fast_icat_keeps_the_reference_errors():
    J = np.eye(2)
    levels = [[hqp.Equality(J, [1.0, 0.0]), hqp.Equality(J, [0.0, 1.0], icat=(1e-3, 1e-2, 1.0))]]
    with pytest.raises(hqp.ConfigurationError):
        FastICAT().solve(levels)
    with pytest.raises(hqp.ConfigurationError):
        FastICAT().solve([])
