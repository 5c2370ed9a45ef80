"""The compiled cascade's Solution cuts its slacks on first read: the same slacks as the
residuals of the answer, before and after pickling, and no other attribute invented."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import hqp


def _levels():
    return [
        [hqp.Inequality([[1.0, 0, 0, 0]], upper=[0.2], name="bound")],
        [hqp.Equality([[1.0, 1, 0, 0], [2.0, 2, 0, 0]], [1.0, 2.0], name="sum")],
        [hqp.Equality([[0, 0, 1.0, 0], [0, 0, 1.0, 0]], [0.5, 0.3], name="conflict")],
    ]


@pytest.mark.parametrize("pickled_first", [False, True])
def test_kernel_slacks_are_the_level_residuals_of_the_answer(pickled_first):
    levels = _levels()
    sol = hqp.CascadeQP(kernel="numba", warm_start=True).solve(levels)
    assert sol.extras["kernel"] == "numba"
    if pickled_first:  # (a benchmark worker sends solutions between processes)
        sol = pickle.loads(pickle.dumps(sol))
    want = [
        np.concatenate([t.residual(sol.x) for t in level]) for level in levels
    ]  # fmt: skip
    assert len(sol.slacks) == len(levels)
    for got, w in zip(sol.slacks, want, strict=True):
        np.testing.assert_allclose(got, w, atol=1e-12)
    assert sol.residuals == pytest.approx([float(w @ w) for w in want], abs=1e-12)
    with pytest.raises(AttributeError):
        sol.not_a_field  # noqa: B018
