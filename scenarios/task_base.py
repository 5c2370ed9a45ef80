"""What every UVMS task shares (docs/tasks.md): the step's :class:`Context`, the banded QP bound
and the :class:`UVMSTask` base class that turns rows into :class:`hqp.Equality` /
:class:`hqp.Inequality`.

The tasks run once per control step, so the helpers here avoid numpy calls on single numbers
(``math`` on floats instead) and build the task objects with the trusted constructors
(``hqp.Equality.trusted``): the rows come from the model, already float64 and finite.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

import hqp
from hqp.rotations import VERSOR_LEMMA_SIN_EPS, versor_lemma

E_Z = np.array([0.0, 0.0, 1.0])
#: Horizontal projection in <w>.
P_HORIZONTAL = np.diag([1.0, 1.0, 0.0])
#: Below this norm a task's direction (tilt axis, misalignment axis, horizontal distance) is
#: undefined; the task row is then zero, which both solvers treat as "nothing to do".
DIRECTION_EPS = 1e-9
#: Below this internal activation an inequality task's QP bound is dropped (the relaxation
#: c(1 − A)/A exceeds any rate the robot can reach long before: c/A > 1e9 c).
BAND_EPS = 1e-9


@dataclass(slots=True)  # (slots: built at every step, ~25 % cheaper)
class Context:
    """What a task may read at one control step."""

    t: float
    kin: object  # robots kinematics of the current state
    model: object  # robots model
    altitude: float = np.inf  # the sensor's projected altitude a (m); inf when no hit
    nu_measured: np.ndarray | None = None  # measured vehicle velocity [v; ω] in <v> (Q10)


def banded_bound(reference: float, activation: float, relax: float, side: str) -> float | None:
    """The QP bound of an inequality task, acting only inside its iCAT activation band.

    ``side = "lower"`` (the task rate must stay above it): ``b = r − c(1 − A)/A``;
    ``side = "upper"``: ``b = r + c(1 − A)/A``; ``None`` (unbounded) when ``A ≤ BAND_EPS``.
    ``r`` is the iCAT reference rate (task units/s), ``A ∈ [0, 1]`` the internal activation and
    ``c = relax`` ≥ 0 the rate scale of the relaxation (gain × band width). At full activation
    the QP asks what iCAT asks (``ẋ ≥ r`` or ``ẋ ≤ r``); towards the band's outer edge the bound
    slides continuously to ±∞, where iCAT's activation reaches 0.
    """
    if activation <= BAND_EPS:
        return None
    slack = relax * (1.0 - activation) / activation
    return reference - slack if side == "lower" else reference + slack


#: The compiled row functions the tasks have loaded, by ``module.function``.
_COMPILED: dict[str, Callable] = {}


def compiled(path: str) -> Callable:
    """The numba function ``path`` (``"module.function"`` of this package, e.g.
    ``"pose_compiled.tool_rows"``), imported on its first use: numba compiles or loads its
    on-disk cache then, on the first step, not when the task catalogue is imported."""
    fn = _COMPILED.get(path)
    if fn is None:
        module, name = path.rsplit(".", 1)
        fn = _COMPILED[path] = getattr(importlib.import_module(f".{module}", __package__), name)
    return fn


def inc01(xmin: float, xmax: float, x: float) -> float:
    """:func:`hqp.bells.inc` ``(xmin, xmax, 0, 1, x)`` of numbers: its scalar path without the
    type dispatch (the same operations; ``(1 − 0)·y + 0 = y`` exactly, ``y ≥ +0``)."""
    s = min(max((x - xmin) / (xmax - xmin), 0.0), 1.0)
    return 0.5 * math.cos(math.pi * s + math.pi) + 0.5


def dec01(xmin: float, xmax: float, x: float) -> float:
    """:func:`hqp.bells.dec` ``(xmin, xmax, 0, 1, x)`` of numbers (see :func:`inc01`)."""
    s = min(max((x - xmin) / (xmax - xmin), 0.0), 1.0)
    return 0.5 * math.cos(math.pi * s) + 0.5


def saturated(values: list[float], limit: float) -> list[float]:
    """:func:`hqp.rotations.saturate` on a list of floats: scaled by ``limit / max|xᵢ|`` when
    that maximum exceeds ``limit`` (the same operations, so the same numbers)."""
    peak = max(map(abs, values))
    if peak > limit:
        scale = limit / peak
        return [v * scale for v in values]
    return values


def versor_lemma_floats(R1: np.ndarray, R2: np.ndarray) -> list[float]:
    """:func:`hqp.rotations.versor_lemma` ``ρ(R1, R2)`` as three floats, from one 3 × 3 product.

    With ``M = R2 R1ᵀ``: ``σ = Σᵢ R1[:, i] × R2[:, i] = vee(M − Mᵀ)`` and ``tr(R1ᵀR2) = tr M``,
    so ``s = ‖σ/2‖``, ``c = (tr M − 1)/2`` and ``ρ = (σ/2)·atan2(s, c)/s``. Parallel frames
    (``s`` ≤ ``VERSOR_LEMMA_SIN_EPS``, ``c > 0``) give ``ρ = 0``; antiparallel ones take the
    reference function.
    """
    # (np.dot: the same BLAS product as ``@``, bit for bit, with less call overhead)
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = np.dot(R2, R1.T).tolist()
    hx, hy, hz = (m21 - m12) / 2.0, (m02 - m20) / 2.0, (m10 - m01) / 2.0
    s = math.sqrt(hx * hx + hy * hy + hz * hz)
    c = (m00 + m11 + m22 - 1.0) / 2.0
    if s > VERSOR_LEMMA_SIN_EPS:
        angle = math.atan2(s, c)
        return [hx * angle / s, hy * angle / s, hz * angle / s]
    if c > 0:  # parallel frames: no rotation (the reference's first special case)
        return [0.0, 0.0, 0.0]
    return versor_lemma(R1, R2).tolist()


def _read_only(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


class UVMSTask:
    """Base class: a named task with iCAT parameters. Subclasses implement :meth:`evaluate`."""

    #: Parameter names a scenario file may set, with their defaults.
    defaults: dict = {}
    icat: tuple[float, float, float] = hqp.DEFAULT_ICAT_PARAMS

    def __init__(self, name: str, nv: int, **params):
        unknown = set(params) - set(self.defaults)
        if unknown:
            raise hqp.ConfigurationError(
                f"task {name!r} ({type(self).__name__}): unknown parameter(s) "
                f"{sorted(unknown)}; allowed: {sorted(self.defaults)}"
            )
        self.name = name
        self.nv = nv
        self.n_arm = nv - 6
        for key, value in {**self.defaults, **params}.items():
            setattr(self, key, np.asarray(value, float) if isinstance(value, list) else value)

    def evaluate(self, ctx: Context, phase: float = 1.0) -> tuple[hqp.Task, float]:
        """The task rows at this step and the task's value (for logging and triggers); ``phase`` is
        the sequencing activation a_p of a transition (iCAT), multiplying the activation."""
        raise NotImplementedError

    # helpers ------------------------------------------------------------------------------------
    def _selection(self, start: int, count: int) -> np.ndarray:
        """The constant rows ``[0, I_count, 0]`` picking ``ẏ[start:start + count]`` (cached,
        read-only: every step's task shares them)."""
        cache: dict[tuple[int, int], np.ndarray] | None = self.__dict__.get("_selections")
        if cache is None:
            cache = self.__dict__["_selections"] = {}
        J = cache.get((start, count))
        if J is None:
            J = np.zeros((count, self.nv))
            J[:, start : start + count] = np.eye(count)
            J = cache[start, count] = _read_only(J)
        return J

    def _zero_row(self) -> np.ndarray:
        """A zero row (1 × nv), shared by every step's task (cached, read-only)."""
        J = self.__dict__.get("_zero_J")
        if J is None:
            J = self.__dict__["_zero_J"] = _read_only(np.zeros((1, self.nv)))
        return J

    def _full_activation(self, m: int, phase: float) -> np.ndarray:
        """``clip(1·a_p)`` on m rows; the phase-1 vector is a shared read-only constant."""
        if phase == 1.0:
            cache = self.__dict__.setdefault("_ones", {})
            if m not in cache:
                cache[m] = _read_only(np.ones(m))
            return cache[m]
        return np.full(m, min(max(phase, 0.0), 1.0))

    def _total_activation(self, activation, phase: float, m: int) -> np.ndarray:
        """``clip(A · a_p, 0, 1)`` (m,): ``activation`` is None (A = I), one float for every row,
        or one entry per row."""
        if activation is None:
            return self._full_activation(m, phase)
        if isinstance(activation, float):
            a = min(max(activation * phase, 0.0), 1.0)
            return np.array((a,)) if m == 1 else np.full(m, a)
        return np.minimum(np.maximum(np.asarray(activation, float) * phase, 0.0), 1.0)

    # The rows are built here from the model: trusted construction skips re-validating them.
    def _equality(self, J, xdot, activation, phase):
        """``J ẏ = ẋ`` (activation: see :meth:`_total_activation`)."""
        if type(xdot) is np.ndarray and xdot.ndim == 1 and xdot.dtype == np.float64:
            b = xdot
        else:
            b = np.asarray(xdot, float).reshape(-1)
        a = None  # A = I at a_p = 1 (most equality tasks, most steps): hqp's shared ones
        if activation is not None or phase != 1.0:
            a = self._total_activation(activation, phase, J.shape[0])
        return hqp.Equality.trusted(J, b, name=self.name, activation=a, icat=self.icat)

    def _rows(self, J, b, phase):
        """:meth:`_equality` at ``A = I`` of a ``b`` the catalogue built itself (a float64
        vector of ``J.shape[0]`` entries): no checks of ``b``, positional arguments."""
        if phase == 1.0:
            return hqp.Equality.trusted(J, b, self.name, None, self.icat)
        return self._equality(J, b, None, phase)

    def _zeros(self, m: int) -> np.ndarray:
        """A zero reference of m entries, shared by every step's task (cached, read-only)."""
        cache: dict[int, np.ndarray] = self.__dict__.setdefault("_zero_rows", {})
        z = cache.get(m)
        if z is None:
            z = cache[m] = _read_only(np.zeros(m))
        return z

    def _inequality(self, J, lower, upper, xdot, activation, phase):
        """``lower ≤ J ẏ ≤ upper`` (``None``: free side) tracking ``ẋ`` in iCAT."""
        m = J.shape[0]
        if m == 1 and type(activation) is float:  # the common one-row case, inlined
            a = min(max(activation * phase, 0.0), 1.0)
            lo = -math.inf if lower is None else lower
            up = math.inf if upper is None else upper
            if type(lo) is float and type(up) is float and type(xdot) is float:
                # the four one-entry rows as views of one array: one numpy call instead of three
                v = np.array((lo, up, xdot, a))
                return hqp.Inequality.trusted_row(J, v, self.name, self.icat)
            a = np.array((a,))
        else:
            a = self._total_activation(activation, phase, m)
        return hqp.Inequality.trusted(
            J, lower, upper, name=self.name, reference=xdot, activation=a, icat=self.icat
        )
