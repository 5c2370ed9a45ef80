"""A three-level hierarchy through both solvers (docs/cascade.md, docs/icat.md)."""

import numpy as np

import hqp

levels = [
    [hqp.Inequality(np.eye(2)[:1], lower=None, upper=np.array([0.2]), name="limit")],
    [hqp.Equality(np.array([[1.0, 1.0]]), np.array([1.0]), name="sum")],
    [hqp.Equality(np.eye(2), np.array([2.0, 2.0]), name="target")],
]
cascade = hqp.CascadeQP(backend="quadprog").solve(levels)
icat = hqp.ICAT().solve(levels)
print("cascade:", cascade.x, "status", cascade.status)
print("icat:   ", icat.x)
# strict priorities: the limit holds exactly, the sum exactly, the target as well as it can
assert np.allclose(cascade.x, [0.2, 0.8])
