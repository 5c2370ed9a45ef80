"""Fast iCAT: the formulas of :mod:`hqp.icat` (docs/icat.md), compiled, on eigendecompositions.

Every matrix iCAT regularises is symmetric positive semi-definite,
``M = XᵀA²X + Xᵀ(I−A)AX + η(I−Q)ᵀ(I−Q)``, so its SVD is an eigendecomposition
``M = V diag(λ) Vᵀ`` with ``σ = |λ|`` (``λ`` is ≥ 0 up to round-off). The regularised
pseudo-inverse ``V diag(σ/(σ² + Dec(0, thr, 0, λ_reg, σ))) Uᵀ`` then reads
``V diag(λ/(λ² + p(|λ|))) Vᵀ`` — the sign of a round-off-negative eigenvalue carried by ``U``
in the SVD is carried by ``λ`` here. ``numpy.linalg.eigh`` (LAPACK ``dsyevd``) on the symmetric
part replaces the SVD; the whole step (every level and the damping task) runs in one compiled
call. :class:`FastICAT` agrees with :class:`hqp.ICAT` to round-off (tests/test_icat_fast.py)
and falls back to it on anything unexpected.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from . import hierarchy
from .errors import ConfigurationError
from .hierarchy import Level
from .icat import DAMPING_PARAMS, ICAT
from .solution import Solution


class FastICAT(ICAT):
    """:class:`hqp.ICAT` with the compiled step; same interface, same answers to round-off."""

    def __init__(self, damping: tuple[float, float, float] = DAMPING_PARAMS):
        super().__init__(damping)
        from . import _icat_kernel  # numba compiles or loads its cache here, not at import

        self._solve = _icat_kernel.solve
        self._damping = np.array(self.damping, dtype=float)
        self.fallbacks = 0

    def __repr__(self) -> str:
        return "FastICAT()"

    def solve(self, levels: Sequence[Level]) -> Solution:
        start = time.perf_counter()
        hierarchy.validate(levels)
        tasks = [t for level in levels for t in level]
        ptr = [0]
        for level in levels:
            ptr.append(ptr[-1] + sum(t.J.shape[0] for t in level))
        params = np.array([_params(k, lv) for k, lv in enumerate(levels, start=1)])
        J = np.concatenate([t.J for t in tasks])
        try:
            Q, rho = self._solve(
                J,
                np.concatenate([t.activation for t in tasks]),
                np.concatenate([t.reference for t in tasks]),
                np.array(ptr, dtype=np.int64),
                params,
                self._damping,
            )
            if not np.all(np.isfinite(rho)):
                raise FloatingPointError("non-finite iCAT step")
        except Exception:  # the reference answers (or raises the documented error) instead
            self.fallbacks += 1
            return super().solve(levels)
        y = J @ rho
        w = []
        for level, a, b in zip(levels, ptr[:-1], ptr[1:], strict=True):
            lo = np.concatenate([t.lower for t in level])
            up = np.concatenate([t.upper for t in level])
            w.append(np.maximum(y[a:b] - up, 0.0) + np.minimum(y[a:b] - lo, 0.0))
        return Solution(
            x=rho,
            slacks=w,
            status=["icat"] * len(levels),
            backend="icat",
            solve_time=time.perf_counter() - start,
            extras={"Q": Q, "kernel": "numba"},
        )


def _params(k: int, level: Level) -> tuple[float, float, float]:
    """The level's common ``(λ, threshold, η)``, as :class:`hqp.ICAT` requires."""
    first = level[0].icat
    if any(t.icat != first for t in level):
        names = ", ".join(f"{t.name}={t.icat}" for t in level)
        raise ConfigurationError(f"level {k}: tasks have different iCAT parameters ({names})")
    return first
