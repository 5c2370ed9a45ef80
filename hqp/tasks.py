"""Task rows of a hierarchy: :class:`Equality` and :class:`Inequality`.

A task here is a block of linear rows on the control vector ``ẏ`` (length ``n``):

* ``Equality(J, target)`` asks for ``J ẏ = target``;
* ``Inequality(J, lower, upper)`` asks for ``lower ≤ J ẏ ≤ upper`` (``None`` or ``±inf`` for a
  free side).

Both also carry what the iCAT solver needs (docs/icat.md): the activation vector ``activation``
(one entry per row, in [0, 1], default ones), the iCAT regularisation parameters
``icat = (λ, threshold, η)`` and, for an inequality, the reference rate ``reference`` that iCAT
tracks while the row is active. The cascaded QP ignores activations and references: it treats
inequality rows as bounds and equality rows as targets (see :mod:`hqp.cascade`).

Inputs are validated at construction; any problem raises an :class:`hqp.HqpError` subclass that
names the task and the array. A task keeps its own read-only float64 copies of the arrays it is
given: editing the caller's arrays afterwards does not change the task.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .errors import BoundsError, NonFiniteError, ShapeError
from .validation import real_array

#: iCAT parameters (λ, threshold, η) of docs/icat.md used by every task unless told otherwise.
DEFAULT_ICAT_PARAMS: tuple[float, float, float] = (1e-4, 1e-2, 10.0)


def interval_residual(y: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """``y`` minus its projection on ``[lower, upper]`` (0 inside, signed excess outside)."""
    return np.maximum(y - upper, 0.0) + np.minimum(y - lower, 0.0)


def _all_finite(a: np.ndarray) -> bool:
    # One reduction instead of an element-wise test: the sum is finite iff every entry is,
    # except when finite entries overflow, which the exact test below then settles.
    return math.isfinite(float(a.sum())) or bool(np.isfinite(a).all())


def _real_array(name: str, task: str, value) -> np.ndarray:
    """A read-only float64 copy of ``value``, owned by the task (:func:`.validation.real_array`)."""
    out = real_array(f"task {task!r}: {name}", value)
    out.setflags(write=False)
    return out


def _matrix(name: str, task: str, value) -> np.ndarray:
    J = _real_array(name, task, value)
    if J.ndim == 1:
        J = J[None, :]
    if J.ndim != 2 or J.shape[0] == 0 or J.shape[1] == 0:
        raise ShapeError(
            f"task {task!r}: {name} must be a non-empty 2-D matrix, got shape {J.shape}"
        )
    if not _all_finite(J):
        raise NonFiniteError(f"task {task!r}: {name} contains NaN or Inf")
    return J


def _vector(name: str, task: str, value, m: int, *, allow_inf: bool = False) -> np.ndarray:
    v = _real_array(name, task, value)
    if v.ndim == 0:
        v = np.full(m, float(v))
    else:
        v = v.reshape(-1)
    if v.shape != (m,):
        raise ShapeError(f"task {task!r}: {name} must have {m} entries (one per row), got {v.size}")
    if allow_inf:
        bad = np.isnan(v)
        if bad.any():
            raise NonFiniteError(
                f"task {task!r}: {name} contains NaN at rows {np.flatnonzero(bad)}"
            )
    elif not _all_finite(v):
        rows = np.flatnonzero(~np.isfinite(v))
        raise NonFiniteError(f"task {task!r}: {name} contains NaN or Inf at rows {rows}")
    v.setflags(write=False)
    return v


def _activation(task: str, value, m: int) -> np.ndarray:
    if value is None:
        return np.ones(m)
    a = _real_array("activation", task, value)
    if a.ndim == 2:  # a diagonal activation matrix is accepted too
        a = np.diag(a)
    a = _vector("activation", task, a, m)
    if a.min() < 0.0 or a.max() > 1.0:
        raise BoundsError(f"task {task!r}: activation entries must lie in [0, 1], got {a}")
    return a


def _icat_params(task: str, value) -> tuple[float, float, float]:
    if value is DEFAULT_ICAT_PARAMS:
        return value
    lam, thr, weight = (float(v) for v in value)
    if not (np.isfinite([lam, thr, weight]).all() and lam >= 0 and thr > 0 and weight >= 0):
        raise BoundsError(
            f"task {task!r}: icat parameters (λ, threshold, priority_weight η) invalid: {value}"
        )
    return lam, thr, weight


@dataclass(frozen=True, eq=False)
class Task:
    """Common part of a task: ``m`` rows ``J`` (m × n), a name and the iCAT inputs."""

    J: np.ndarray
    name: str = "task"
    activation: np.ndarray | None = None
    icat: tuple[float, float, float] = DEFAULT_ICAT_PARAMS

    if TYPE_CHECKING:  # what every concrete task (Equality, Inequality) provides

        @property
        def lower(self) -> np.ndarray: ...
        @property
        def upper(self) -> np.ndarray: ...
        @property
        def reference(self) -> np.ndarray: ...

    @property
    def m(self) -> int:
        """Number of rows."""
        return self.J.shape[0]

    @property
    def n(self) -> int:
        """Number of control variables."""
        return self.J.shape[1]

    def _validate_common(self) -> None:
        object.__setattr__(self, "J", _matrix("J", self.name, self.J))
        object.__setattr__(self, "activation", _activation(self.name, self.activation, self.m))
        object.__setattr__(self, "icat", _icat_params(self.name, self.icat))


@dataclass(frozen=True, eq=False, init=False)
class Equality(Task):
    """``J ẏ = target``; iCAT tracks ``target`` with the task's activation."""

    target: np.ndarray = field(default=None)  # type: ignore[arg-type]  # set by __init__

    def __init__(
        self, J, target, name: str = "equality", activation=None, icat=DEFAULT_ICAT_PARAMS
    ):
        object.__setattr__(self, "J", J)
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "activation", activation)
        object.__setattr__(self, "icat", icat)
        self._validate_common()
        object.__setattr__(self, "target", _vector("target", name, target, self.m))

    @classmethod
    def trusted(cls, J, target, name="equality", activation=None, icat=DEFAULT_ICAT_PARAMS):
        """Construction without validation, for library code that built the arrays itself.

        The caller guarantees what :meth:`__init__` checks: ``J`` a finite float64 m × n
        matrix, ``target`` and ``activation`` finite float64 vectors of m entries (``activation``
        in [0, 1], or None). User input goes through the validating constructor.
        """
        task = object.__new__(cls)
        d = task.__dict__  # filled at once: no frozen-dataclass __setattr__ per field (~3 µs)
        d["J"] = J
        d["name"] = name
        d["activation"] = _constant(1.0, J.shape[0]) if activation is None else activation
        d["icat"] = icat
        d["target"] = target
        return task

    @property
    def lower(self) -> np.ndarray:
        return self.target

    @property
    def upper(self) -> np.ndarray:
        return self.target

    @property
    def reference(self) -> np.ndarray:
        """The rate iCAT tracks: the target itself."""
        return self.target

    def residual(self, x: np.ndarray) -> np.ndarray:
        """Slack ``w = J x − target`` of this task at ``x`` (row order)."""
        return self.J @ x - self.target


@dataclass(frozen=True, eq=False, init=False)
class Inequality(Task):
    """``lower ≤ J ẏ ≤ upper`` (``None``/``±inf`` for a free side).

    ``reference`` is the rate iCAT tracks while the row is active; when omitted it is the point
    of ``[lower, upper]`` nearest to zero, which is zero whenever the interval contains it.
    """

    # set by __init__ (init=False): the None defaults never survive construction
    lower: np.ndarray = field(default=None)  # type: ignore[arg-type]
    upper: np.ndarray = field(default=None)  # type: ignore[arg-type]
    reference: np.ndarray = field(default=None)  # type: ignore[arg-type]

    def __init__(
        self,
        J,
        lower=None,
        upper=None,
        name: str = "inequality",
        reference=None,
        activation=None,
        icat=DEFAULT_ICAT_PARAMS,
    ):
        object.__setattr__(self, "J", J)
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "activation", activation)
        object.__setattr__(self, "icat", icat)
        self._validate_common()
        m = self.m
        lo = (
            np.full(m, -np.inf)
            if lower is None
            else _vector("lower", name, lower, m, allow_inf=True)
        )
        up = (
            np.full(m, np.inf)
            if upper is None
            else _vector("upper", name, upper, m, allow_inf=True)
        )
        if not (lo <= up).all() or lo.max() == np.inf or up.min() == -np.inf:
            if (lo == np.inf).any() or (up == -np.inf).any():
                raise BoundsError(f"task {name!r}: lower may not be +inf nor upper -inf")
            rows = np.flatnonzero(lo > up)
            raise BoundsError(f"task {name!r}: lower > upper at rows {rows.tolist()}")
        if reference is None:
            ref = np.minimum(np.maximum(0.0, lo), up)
        else:
            ref = _vector("reference", name, reference, m)
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", up)
        object.__setattr__(self, "reference", ref)

    @classmethod
    def trusted(
        cls,
        J,
        lower=None,
        upper=None,
        name="inequality",
        reference=None,
        activation=None,
        icat=DEFAULT_ICAT_PARAMS,
    ):
        """Construction without validation (see :meth:`Equality.trusted`): the caller
        guarantees float64 inputs of the right shapes with ``lower ≤ upper`` (``None`` for a
        free side; a scalar is repeated on every row)."""
        m = J.shape[0]
        lo = _constant(-np.inf, m) if lower is None else _trusted_rows(lower, m)
        up = _constant(np.inf, m) if upper is None else _trusted_rows(upper, m)
        ref = np.minimum(np.maximum(0.0, lo), up) if reference is None else reference
        task = object.__new__(cls)
        d = task.__dict__  # (see Equality.trusted)
        d["J"] = J
        d["name"] = name
        d["activation"] = _constant(1.0, m) if activation is None else activation
        d["icat"] = icat
        d["lower"] = lo
        d["upper"] = up
        d["reference"] = _trusted_rows(ref, m)
        return task

    @classmethod
    def trusted_row(cls, J, values, name="inequality", icat=DEFAULT_ICAT_PARAMS):
        """A one-row task from ``values = (lower, upper, reference, activation)``, a float64
        array of four entries whose one-entry views become the task's vectors: the task
        :meth:`trusted` builds from ``(J, values[0:1], values[1:2], name, values[2:3],
        values[3:4], icat)``, without its per-argument checks (~0.6 µs of a 1.2 µs call). The
        caller guarantees ``J`` of one row and ``lower ≤ upper`` (``±inf`` for a free side)."""
        task = object.__new__(cls)
        d = task.__dict__  # (see Equality.trusted; the same fields in the same order)
        d["J"] = J
        d["name"] = name
        d["activation"] = values[3:4]
        d["icat"] = icat
        d["lower"] = values[0:1]
        d["upper"] = values[1:2]
        d["reference"] = values[2:3]
        return task

    def residual(self, x: np.ndarray) -> np.ndarray:
        """Slack ``w`` of this task at ``x``: ``J x`` minus its projection on ``[lower, upper]``."""
        y = self.J @ x
        return interval_residual(y, self.lower, self.upper)


#: Read-only constant rows (ones, ±inf) shared by trusted tasks: a control loop builds the same
#: free bounds and full activations at every step. Read-only, so sharing cannot leak edits.
_CONSTANTS: dict[tuple[float, int], np.ndarray] = {}


def _constant(value: float, m: int) -> np.ndarray:
    """A shared read-only vector of m entries ``value``."""
    out = _CONSTANTS.get((value, m))
    if out is None:
        out = np.full(m, value)
        out.setflags(write=False)
        _CONSTANTS[value, m] = out
    return out


def _trusted_rows(value, m: int) -> np.ndarray:
    """``value`` as m float64 entries (an array is taken as is, a scalar repeated)."""
    if type(value) is np.ndarray and value.shape == (m,):
        return value
    if isinstance(value, float):  # (np.array of a tuple: ~2× cheaper than np.full for one row)
        return np.array((value,)) if m == 1 else np.full(m, value)
    if np.ndim(value) == 0:
        return np.full(m, float(value))
    return np.asarray(value, dtype=float).reshape(m)
