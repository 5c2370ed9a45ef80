"""The cascaded QP (docs/cascade.md, docs/numerics.md): one QP per priority level, higher
levels locked at their optimum.

Level ``k`` solves ``min ½‖w‖²`` over ``(ẏ, w)`` subject to ``l_k ≤ J_k ẏ − w ≤ u_k`` and every
higher level ``j`` locked at its optimal slack ``w_j*``; a last level minimises ``‖ẏ‖²``, which
makes ``ẏ`` unique.

How the locks are kept exact and rank-safe (the level loop is :class:`hqp.cascade_run._Run`):

* **Nullspace parametrisation.** Locked *equality* rows (equality tasks, ``lower == upper``
  rows, and inequality rows whose optimal slack is non-zero) are never handed to a backend:
  the cascade keeps ``x`` and an orthonormal basis ``Z`` of their nullspace, updated by SVD of
  the row-normalised rows with the rank decided by ``numerics.rank_tol``.
* **Inequality locks.** Rows met with zero slack stay inequalities for every lower level.
* **Closed form first.** A level's equality rows get their least-squares step in ``Z``; if it
  meets the level's inequality rows and every locked inequality, no QP is needed.
* **Exact level QPs.** Otherwise the level QP goes to the backend in the level's own basis
  and every answer is certified by its KKT conditions (:mod:`hqp.active_set`); a failed or
  uncertified answer is replaced by hqp's own active-set solve, then by other backends, and
  the :class:`Solution` records it in ``fallbacks`` (:mod:`hqp.level_qp`). Valid input never
  raises.
* **Refinement.** The answer's own structure is solved once more for a correction with
  exactly rounded residuals (:mod:`hqp.refine`): near-singular stacks no longer lose 1e-7 of a
  level to the round-off of their locks.

Every tolerance is a field of :class:`hqp.CascadeNumerics`, passed per solver.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence

import numpy as np

from . import hierarchy
from .backends import (
    BACKEND_SETTINGS,
    CASCADE_NUMERICS,
    DEFAULT_CASCADE_NUMERICS,
    resolve_backend,
    solve_dense_qp,
)
from .bound_scale import (
    BOUND_RESCALE_LIMIT,
    bound_scale,
    scaled,
    stacked_bound_scale,
    unscaled,
)
from .cascade_run import _Run
from .errors import BackendError, ConfigurationError
from .hierarchy import Level
from .last_place import search_last_places
from .numerics import DEFAULT_NUMERICS, CascadeNumerics
from .refine import refine
from .solution import Solution

# Module-level names of the default tolerances, kept for readers of older code.
RANK_TOL = DEFAULT_NUMERICS.rank_tol
ACTIVE_TOL = DEFAULT_NUMERICS.active_tol
FEASIBILITY_TOL = DEFAULT_NUMERICS.feasibility_tol
PARALLEL_TOL = DEFAULT_NUMERICS.parallel_tol

__all__ = ["CascadeQP", "_Run"]


class CascadeQP:
    """Cascaded-QP hierarchical solver on a :mod:`qpsolvers` backend.

    Args:
        backend: any installed qpsolvers backend (``"proxsuite"`` is accepted for ``proxqp``).
        settings: backend settings overriding :data:`hqp.backends.BACKEND_SETTINGS`; unknown
            keys raise :class:`ConfigurationError` here, not at the first solve.
        numerics: every tolerance of the cascade (:class:`hqp.CascadeNumerics`).
        regularization, proximal_refinements: override the backend's CASCADE_NUMERICS entry
            (``ε ≥ 0``, relative to the largest diagonal entry of the level Hessian).
        rank_tol, active_tol, feasibility_tol: shortcuts that replace those fields of
            ``numerics``.
        damping: Tikhonov weight ``μ ≥ 0`` on the step of levels with equality rows, 0 (off)
            by default: such a level minimises ``‖w‖² + μ‖Δẏ‖²`` (closed form ``σ/(σ² + μ)``
            per singular value), which bounds the gain from task rates to ``ẏ`` by
            ``1/(2√μ)`` near singularities. With ``μ > 0`` each equality level is off its
            exact optimum by a relative ``μ/σ²``; ``0`` gives the exact lexicographic answer.
        kernel: ``"numpy"`` (this readable reference) or ``"numba"`` (the compiled fast path of
            docs/performance.md, with this reference as its fallback: same optima).
        warm_start: fast path only: start each level's active set from the previous solve of
            the same structure (certified, so the answer is the cold solve's).
    """

    transitions = "blend"  # hqp.protocol: the two actions' answers blended

    def __init__(
        self,
        backend: str = "quadprog",
        settings: Mapping | None = None,
        *,
        numerics: CascadeNumerics | None = None,
        regularization: float | None = None,
        rank_tol: float | None = None,
        active_tol: float | None = None,
        feasibility_tol: float | None = None,
        proximal_refinements: int | None = None,
        damping: float = 0.0,
        kernel: str = "numpy",
        warm_start: bool = True,
    ):
        if not isinstance(backend, str):
            raise ConfigurationError(f"backend must be a name (str), got {backend!r}")
        self.backend = resolve_backend(backend)
        if settings is not None and not isinstance(settings, Mapping):
            raise ConfigurationError(f"settings must be a dict, got {type(settings).__name__}")
        self.settings = {**BACKEND_SETTINGS.get(self.backend, {}), **dict(settings or {})}
        self.numerics = _numerics(numerics, rank_tol, active_tol, feasibility_tol)
        default_eps, default_refinements = CASCADE_NUMERICS.get(
            self.backend, DEFAULT_CASCADE_NUMERICS
        )
        self.regularization = _nonnegative(
            "regularization", default_eps if regularization is None else regularization
        )
        refinements = default_refinements if proximal_refinements is None else proximal_refinements
        if isinstance(refinements, bool) or not isinstance(refinements, int) or refinements < 0:
            raise ConfigurationError(
                f"proximal_refinements must be an int ≥ 0, got {proximal_refinements!r}"
            )
        self.proximal_refinements = refinements
        self.damping = _nonnegative("damping", damping)
        if settings:
            _probe_settings(self.backend, self.settings, sorted(settings))
        # kernel="numba": the compiled fast path, this reference as its fallback (hqp/warm.py)
        self._fast = None if kernel == "numpy" else _fast_path(self, kernel, warm_start)

    # Tolerances as attributes, for code written against the earlier interface.
    @property
    def rank_tol(self) -> float:
        return self.numerics.rank_tol

    @property
    def active_tol(self) -> float:
        return self.numerics.active_tol

    @property
    def feasibility_tol(self) -> float:
        return self.numerics.feasibility_tol

    def numerics_for(self, backend: str) -> tuple[float, int]:
        """``(ε, proximal refinements)`` for ``backend`` (this solver's own, or the preset)."""
        if backend == self.backend:
            return self.regularization, self.proximal_refinements
        return CASCADE_NUMERICS.get(backend, DEFAULT_CASCADE_NUMERICS)

    def settings_for(self, backend: str) -> dict:
        """Settings of a fallback backend: its preset."""
        return dict(BACKEND_SETTINGS.get(backend, {}))

    def __repr__(self) -> str:
        extra = f", damping={self.damping:g}" if self.damping else ""
        return f"CascadeQP(backend={self.backend!r}{extra})"

    def solve(self, levels: Sequence[Level]) -> Solution:
        """Solve ``levels`` (highest priority first) and return the :class:`Solution`."""
        sol = self._fast.solve(levels) if self._fast is not None else self._solve(levels)
        if np.all(np.abs(sol.x) < BOUND_RESCALE_LIMIT) or "bounds_scaled_by" in sol.extras:
            return sol  # (the comparison is false on NaN too)
        # Bounds near the range of doubles (hqp.bound_scale): read only when the answer is not
        # finite or beyond the limit (its squares near overflow, its levels' comparisons with
        # them), since reading every task's bounds costs more than a mission step's solve.
        factor = bound_scale(levels)
        if factor == 1.0:
            return sol
        return unscaled(self.solve(scaled(levels, factor)), factor)

    def _solve(self, levels: Sequence[Level]) -> Solution:
        """The numpy cascade on ``levels`` as given."""
        start = time.perf_counter()
        n = hierarchy.validate(levels)
        stacked = [hierarchy.stack(level, n) for level in levels]
        factor = stacked_bound_scale(stacked)
        if factor != 1.0:  # bounds near the range of doubles (hqp.bound_scale)
            return unscaled(self._solve(scaled(levels, factor)), factor)
        run = _Run(self, n)
        status, level_times = [], []
        for k, level in enumerate(stacked, start=1):
            t0 = time.perf_counter()
            status.append(run.solve_level(k, level))
            level_times.append(time.perf_counter() - t0)
        run.minimise_norm(len(stacked) + 1)
        # Exact residuals, one more solve of the answer's own structure (docs/numerics.md §2
        # step 10); a damped level is not a least-squares optimum, so nothing to refine there.
        # Then the doubles next to it, where the rounding of ẏ is visible (hqp.last_place).
        x = run.x
        if self.damping == 0:
            x = refine(stacked, x, self.numerics, finish=search_last_places)
        return Solution(
            x=x,
            slacks=[s.residual(x) for s in stacked],
            status=status,
            backend=self.backend,
            solve_time=time.perf_counter() - start,
            qp_calls=run.qp_calls,
            fallbacks=dict(run.fallbacks),
            dropped=dict(run.dropped),
            level_times=level_times,
            active_sets=[s.active_rows(x, self.numerics.active_tol) for s in stacked],
        )


def _fast_path(solver: CascadeQP, kernel: str, warm_start: bool):
    from .warm import KERNELS, KernelCascade

    if kernel not in KERNELS:
        raise ConfigurationError(f"unknown cascade kernel {kernel!r}; use one of {KERNELS}")
    return KernelCascade(solver, warm_start)


def _numerics(numerics, rank_tol, active_tol, feasibility_tol) -> CascadeNumerics:
    if numerics is None:
        numerics = DEFAULT_NUMERICS
    elif not isinstance(numerics, CascadeNumerics):
        raise ConfigurationError(
            f"numerics must be a hqp.CascadeNumerics, got {type(numerics).__name__}"
        )
    changes = {
        name: value
        for name, value in (
            ("rank_tol", rank_tol),
            ("active_tol", active_tol),
            ("feasibility_tol", feasibility_tol),
        )
        if value is not None
    }
    if not changes:
        return numerics
    import dataclasses

    return dataclasses.replace(numerics, **changes)


def _nonnegative(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise ConfigurationError(f"{name} must be a finite number ≥ 0, got {value!r}")
    if not (np.isfinite(value) and value >= 0):
        raise ConfigurationError(f"{name} must be a finite number ≥ 0, got {value!r}")
    return float(value)


def _probe_settings(backend: str, settings: dict, given: list[str]) -> None:
    """Solve a one-variable QP with ``settings`` (hqp's defaults for the backend and the
    caller's ``given`` keys): unknown or ill-typed keys fail here, naming the caller's keys."""
    one = np.ones((1, 1))
    try:
        solve_dense_qp(one, np.zeros(1), one, -one[0], one[0], backend, settings, 0)
    except BackendError as exc:
        if exc.__cause__ is None:  # the backend ran and merely stopped short: settings are valid
            return
        raise ConfigurationError(
            f"backend {backend!r} rejects the settings {given} (passed with hqp's defaults for "
            f"it): {exc.__cause__ or exc}"
        ) from exc
