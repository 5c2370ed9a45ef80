"""A hierarchy is a list of levels; a level is a list of tasks whose rows are stacked in order.

This module validates a hierarchy and stacks each level into one block of rows, the form both
solvers consume.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .errors import ConfigurationError, ShapeError
from .lsi import row_norms
from .tasks import Equality, Task, interval_residual

Level = Sequence[Task]


@dataclass(frozen=True)
class StackedLevel:
    """The rows of one level: ``lower ≤ J ẏ ≤ upper`` with ``is_equality`` marking ``J ẏ = b``."""

    J: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    is_equality: np.ndarray
    tasks: tuple[Task, ...]

    @property
    def m(self) -> int:
        return self.J.shape[0]

    @cached_property
    def norm(self) -> float:
        """``‖J‖`` (Frobenius; 0 for no rows), read by every comparison of two answers."""
        return float(np.linalg.norm(row_norms(self.J))) if self.J.size else 0.0

    def active_rows(self, x: np.ndarray, tol: float) -> np.ndarray:
        """Indices (task-row order) of the inequality rows at a bound or beyond it at ``x``.

        A row is at a bound when ``|J_i x − bound| ≤ tol · ‖J_i‖‖x‖``; rows of
        equality tasks are not listed, ``lower == upper`` rows of inequalities always are.
        """
        ineq = ~self.is_equality
        if not ineq.any():
            return np.zeros(0, dtype=int)
        J, lo, up = self.J[ineq], self.lower[ineq], self.upper[ineq]
        y = J @ x
        peak = np.abs(J).max(axis=1)
        safe = np.where(peak > 0, peak, 1.0)
        scale = peak * np.linalg.norm(J / safe[:, None], axis=1) * float(np.linalg.norm(x))
        with np.errstate(invalid="ignore"):
            at_lo = np.isfinite(lo) & (y <= lo + tol * scale)
            at_up = np.isfinite(up) & (y >= up - tol * scale)
        return np.flatnonzero(ineq)[at_lo | at_up]

    def residual(self, x: np.ndarray) -> np.ndarray:
        """Slack ``w = J x − proj_[lower, upper](J x)`` (equality rows: ``J x − b``)."""
        y = self.J @ x
        return interval_residual(y, self.lower, self.upper)


def validate(levels: Sequence[Level]) -> int:
    """Check the hierarchy's structure and return the number of control variables ``n``.

    A level may be empty (it is trivially met); a hierarchy with no task at all is an error.
    """
    if isinstance(levels, Task) or not isinstance(levels, Sequence) or len(levels) == 0:
        raise ConfigurationError("a hierarchy must be a non-empty list of levels (lists of tasks)")
    n = None
    for k, level in enumerate(levels, start=1):
        if isinstance(level, Task):
            raise ConfigurationError(f"level {k} must be a list of tasks, got a single task")
        for task in level:  # an empty level is valid: it asks nothing
            if not isinstance(task, Task):
                raise ConfigurationError(f"level {k} holds {type(task).__name__}, not a task")
            if n is None:
                n = task.n
            elif task.n != n:
                raise ShapeError(
                    f"task {task.name!r} (level {k}) has {task.n} columns, expected {n} "
                    "(every task of a hierarchy acts on the same control vector)"
                )
    if n is None:
        raise ConfigurationError("every level is empty: the hierarchy has no task to size ẏ")
    return n


def stack(level: Level, n: int | None = None) -> StackedLevel:
    """Stack a level's tasks into one :class:`StackedLevel` (``n`` sizes an empty level)."""
    tasks = tuple(level)
    if not tasks:
        if n is None:
            raise ConfigurationError("an empty level needs the number of variables n")
        empty = np.zeros(0)
        return StackedLevel(np.zeros((0, n)), empty, empty, np.zeros(0, dtype=bool), tasks)
    if len(tasks) == 1:
        t = tasks[0]
        eq = np.full(t.m, isinstance(t, Equality))
        return StackedLevel(t.J, t.lower, t.upper, eq, tasks)
    return StackedLevel(
        J=np.vstack([t.J for t in tasks]),
        lower=np.concatenate([t.lower for t in tasks]),
        upper=np.concatenate([t.upper for t in tasks]),
        is_equality=np.concatenate([np.full(t.m, isinstance(t, Equality)) for t in tasks]),
        tasks=tasks,
    )
