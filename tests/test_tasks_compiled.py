"""The compiled joint-limit rows (scenarios/tasks_compiled.py) are the Python-float rows, bit for
bit, and the trusted task constructors build what the validating ones build."""

from __future__ import annotations

import numpy as np
import pytest
from hqp.scenarios.task_base import BAND_EPS
from hqp.scenarios.tasks_compiled import joint_limit_rows

import hqp
from hqp import robots


def _limits(model, delta):
    lo, hi = model.jlmin, model.jlmax
    return np.array([lo, hi, lo + delta, hi - delta, (lo + hi) / 2.0])


@pytest.mark.parametrize("delta, gain", [(0.1, 0.5), (0.6, 0.3)])
def test_compiled_joint_limit_rows_equal_the_python_floats_bit_for_bit(delta, gain):
    model = robots.load("dexrov", arm="maris")
    limits = _limits(model, delta)
    rng = np.random.default_rng(7)
    for i in range(400):
        # joints anywhere in and beyond their limits, some exactly on a band edge
        q = rng.uniform(model.jlmin - 0.2, model.jlmax + 0.2)
        if i % 10 == 0:
            q[: q.size // 2] = limits[2 + i % 2, : q.size // 2]
        phase = (1.0, 0.0, 0.37, 1.0 - 1e-12)[i % 4]
        fast, slow = np.empty((4, q.size)), np.empty((4, q.size))
        m_fast = joint_limit_rows(q, limits, gain, gain * delta, phase, BAND_EPS, fast)
        m_slow = joint_limit_rows.py_func(q, limits, gain, gain * delta, phase, BAND_EPS, slow)
        assert m_fast == m_slow
        assert fast.tobytes() == slow.tobytes()  # same bits, infinities included


def test_a_changed_formula_is_seen_by_the_bitwise_comparison():
    """The comparison above can fail: one ulp off in a single entry is caught."""
    model = robots.load("dexrov", arm="maris")
    q = (model.jlmin + model.jlmax) / 2.0
    rows = np.empty((4, q.size))
    joint_limit_rows(q, _limits(model, 0.1), 0.5, 0.05, 1.0, BAND_EPS, rows)
    other = rows.copy()
    other[2, 3] = np.nextafter(other[2, 3], np.inf)
    assert rows.tobytes() != other.tobytes()


def test_trusted_tasks_hold_what_the_validating_constructors_hold():
    rng = np.random.default_rng(3)
    J = rng.standard_normal((3, 5))
    lo, up, ref, act = -rng.random(3), rng.random(3), rng.random(3) - 0.5, rng.random(3)
    pairs = [
        (hqp.Equality.trusted(J, up, name="e", activation=act), hqp.Equality(J, up, "e", act)),
        (hqp.Equality.trusted(J, up, name="e"), hqp.Equality(J, up, "e")),
        (
            hqp.Inequality.trusted(J, lo, up, name="i", reference=ref, activation=act),
            hqp.Inequality(J, lo, up, "i", ref, act),
        ),
        (hqp.Inequality.trusted(J, lo, None, name="i"), hqp.Inequality(J, lo, None, "i")),
        (
            hqp.Inequality.trusted(J[:1], 0.25, None, "i", 0.5),
            hqp.Inequality(J[:1], 0.25, None, "i", 0.5),
        ),
    ]
    for fast, checked in pairs:
        assert type(fast) is type(checked)
        assert vars(fast).keys() == vars(checked).keys()
        for key, value in vars(checked).items():
            np.testing.assert_array_equal(getattr(fast, key), value, err_msg=key)
        with pytest.raises(AttributeError):  # still frozen
            fast.name = "other"
