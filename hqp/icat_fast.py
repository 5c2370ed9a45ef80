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
from .hierarchy import Level
from .icat import DAMPING_PARAMS, ICAT, level_params
from .solution import Solution
from .tasks import interval_residual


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
        tasks: list = []
        ptr = [0]  # every level's rows, for the slacks
        solved = [0]  # the non-empty levels' rows, for the kernel (an empty level asks nothing)
        params = []
        for k, level in enumerate(levels, start=1):
            ptr.append(ptr[-1] + sum([t.J.shape[0] for t in level]))
            if level:
                tasks.extend(level)
                solved.append(ptr[-1])
                params.append(level_params(k, level))
        J = np.concatenate([t.J for t in tasks])
        try:
            Q, rho = self._solve(
                J,
                np.concatenate([t.activation for t in tasks]),
                np.concatenate([t.reference for t in tasks]),
                np.array(solved, dtype=np.int64),
                np.array(params),
                self._damping,
            )
            if not np.isfinite(rho).all():
                raise FloatingPointError("non-finite iCAT step")
        except Exception:  # the reference answers (or raises the documented error) instead
            self.fallbacks += 1
            return super().solve(levels)
        # every level's slack at once, then split per level (views of one array)
        lower = np.concatenate([t.lower for t in tasks])
        upper = np.concatenate([t.upper for t in tasks])
        w = interval_residual(J @ rho, lower, upper)
        return Solution(
            x=rho,
            slacks=[w[a:b] for a, b in zip(ptr[:-1], ptr[1:], strict=True)],
            status=["icat"] * len(levels),
            backend="icat",
            solve_time=time.perf_counter() - start,
            extras={"Q": Q, "kernel": "numba"},
        )
