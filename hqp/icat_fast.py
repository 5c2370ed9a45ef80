"""Fast iCAT: the formulas of :mod:`hqp.icat` (docs/icat.md), compiled, rearranged exactly.

Every matrix iCAT regularises is symmetric positive semi-definite,
``M = XᵀA²X + Xᵀ(I−A)AX + η(I−Q)ᵀ(I−Q)``, so its SVD is an eigendecomposition
``M = V diag(λ) Vᵀ`` with ``σ = |λ|`` (``λ`` is ≥ 0 up to round-off). The regularised
pseudo-inverse ``V diag(σ/(σ² + Dec(0, thr, 0, λ_reg, σ))) Uᵀ`` then reads
``V diag(λ/(λ² + p(|λ|))) Vᵀ`` — the sign of a round-off-negative eigenvalue carried by ``U``
in the SVD is carried by ``λ`` here. The whole step (every level and the damping task) runs in
one compiled call (:mod:`hqp._icat_kernel`), which skips what contributes nothing (levels and rows
with zero activation), takes ``P2`` from the m×m Gram matrix, ``P1 = P2`` while ``Q = I``, and a
Cholesky solve wherever no eigenvalue is regularised (docs/performance.md, "Fast iCAT").
:class:`FastICAT` agrees with :class:`hqp.ICAT` to round-off (tests/test_icat_fast.py) and falls
back to it on anything unexpected.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from . import hierarchy
from .hierarchy import Level
from .icat import DAMPING_PARAMS, ICAT, level_params
from .solution import Solution

#: Structures (rows per level, iCAT parameters) whose kernel arrays a solver keeps; a control
#: loop meets a handful, a random test stream many: past this the store is emptied.
MAX_STRUCTURES = 64


class FastICAT(ICAT):
    """:class:`hqp.ICAT` with the compiled step; same interface, same answers to round-off."""

    def __init__(self, damping: tuple[float, float, float] = DAMPING_PARAMS):
        super().__init__(damping)
        from . import _icat_kernel  # numba compiles or loads its cache here, not at import

        self._solve = _icat_kernel.solve
        self._damping = np.array(self.damping, dtype=float)
        self._structures: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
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
        rows = 0
        for k, level in enumerate(levels, start=1):
            if level:
                for t in level:
                    rows += t.J.shape[0]
                tasks.extend(level)
                solved.append(rows)
                params.append(level[0].icat if len(level) == 1 else level_params(k, level))
            ptr.append(rows)
        bounds, level_params_array = self._structure(solved, params)
        J = np.concatenate([t.J for t in tasks])
        # activations, references, lower and upper bounds in one array (the kernel slices it)
        rows_data = np.concatenate(
            [t.activation for t in tasks]
            + [t.reference for t in tasks]
            + [t.lower for t in tasks]
            + [t.upper for t in tasks]
        )
        try:
            Q, rho, w, ok = self._solve(J, rows_data, bounds, level_params_array, self._damping)
            if not ok:
                raise FloatingPointError("non-finite iCAT step")
        except Exception:  # the reference answers (or raises the documented error) instead
            self.fallbacks += 1
            return super().solve(levels)
        sol = Solution.kernel_answer(
            x=rho,
            w=w,
            slices=[slice(a, b) for a, b in zip(ptr[:-1], ptr[1:], strict=True)],
            status=["icat"] * len(levels),
            backend="icat",
            dropped={},
            extras={"Q": Q, "kernel": "numba"},
        )
        sol.solve_time = time.perf_counter() - start
        return sol

    def _structure(self, solved: list[int], params: list) -> tuple[np.ndarray, np.ndarray]:
        """The kernel's row bounds and per-level parameters, built once per structure."""
        key = (tuple(solved), tuple(params))
        arrays = self._structures.get(key)
        if arrays is None:
            if len(self._structures) >= MAX_STRUCTURES:
                self._structures.clear()
            arrays = (np.array(solved, dtype=np.int64), np.array(params, dtype=float))
            self._structures[key] = arrays
        return arrays
