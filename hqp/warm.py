"""The fast path of :class:`hqp.CascadeQP`: the compiled kernel with warm start across calls.

``CascadeQP(..., kernel="numba", warm_start=True)`` hands each solve to :class:`KernelCascade`
(docs/performance.md):

* the hierarchy is validated as on the reference path, then stacked once into one row block
  ``J`` with bounds and a row kind (equality / ``l = u`` / inequality / free);
* :func:`hqp._kernel.solve` runs the whole cascade (closed form, then the certified active set);
* **warm start**: the active-set guesses a solve ends with are kept per *structure* (the number
  of variables, the rows per level and their kinds) and seed the next solve of that structure —
  a control loop solving the same hierarchy at every step, or the two hierarchies of a
  coordination step, each find their own. A guess only seeds the search: every answer is
  certified by its KKT conditions, so a warm solve returns the cold solve's optimum;
* **fallback**: when the kernel cannot certify a level (or raises, or is not installed) the
  solve is redone by the reference numpy cascade on the chosen backend, so valid input never
  fails on the fast path either. ``Solution.extras["kernel"]`` says which path answered, and
  ``Solution.fallbacks`` names the level the kernel could not certify and why.
"""

from __future__ import annotations

import copy
import time
from collections import OrderedDict
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from . import hierarchy
from .hierarchy import Level
from .solution import Solution
from .tasks import Equality, Task

if TYPE_CHECKING:
    from .cascade import CascadeQP

#: Kernels :class:`hqp.CascadeQP` accepts.
KERNELS = ("numpy", "numba")
#: Stationarity / multiplier-sign tolerance of the kernel's KKT certificate, relative to the
#: size of the level's gradient terms (docs/performance.md).
DUAL_TOL = 1e-9
#: Active-set updates per level before the kernel gives the level to the reference.
MAX_ACTIVE_SET_ITERATIONS = 100
#: Structures whose guesses are kept (least recently used dropped first).
WARM_CACHE_SIZE = 32

_STATUS = {1: "closed-form", 2: "active-set", 3: "locked"}


def stack_rows(levels: Sequence[Level]):
    """``(J, lower, upper, is_equality, ptr)`` of a validated hierarchy, levels stacked in order
    (``ptr[k]:ptr[k + 1]`` are level ``k``'s rows; ``is_equality`` as ``uint8``)."""
    tasks: list[Task] = []
    ptr = [0]
    for level in levels:
        tasks.extend(level)
        ptr.append(ptr[-1] + sum(t.J.shape[0] for t in level))
    J = np.concatenate([t.J for t in tasks])
    lo = np.concatenate([t.lower for t in tasks])
    up = np.concatenate([t.upper for t in tasks])
    eq = np.repeat(
        np.array([isinstance(t, Equality) for t in tasks], dtype=np.uint8),
        [t.J.shape[0] for t in tasks],
    )
    return J, lo, up, eq, np.array(ptr, dtype=np.int64)


class KernelCascade:
    """Compiled cascade with warm start and reference fallback, for one :class:`CascadeQP`."""

    def __init__(self, solver: CascadeQP, warm_start: bool = True):
        from . import _kernel  # numba compiles (or loads its on-disk cache) here, not at import

        self._kernel = _kernel
        self.reference = copy.copy(solver)
        self.reference._fast = None  # the same settings, on the numpy path
        self.warm_start = warm_start
        self._guesses: OrderedDict[tuple, tuple[np.ndarray, ...]] = OrderedDict()
        self._bounds: dict[tuple, list[int]] = {}
        self.counts = {"kernel": 0, "warm": 0, "fallback": 0}
        s = solver
        self._tols = np.array([s.rank_tol, s.feasibility_tol, DUAL_TOL, s.numerics.roundoff_tol])
        self._active_tol = float(s.active_tol)
        self._damping = float(s.damping)

    def solve(self, levels: Sequence[Level]) -> Solution:
        start = time.perf_counter()
        n = hierarchy.validate(levels)
        tasks: list[Task] = []
        sizes = []
        for level in levels:
            tasks.extend(level)
            sizes.append(len(level))
        # the structure: what the kept guesses (and the row flags ``eq``, ``ptr``) depend on
        key = (n, tuple(sizes), tuple((t.J.shape[0], isinstance(t, Equality)) for t in tasks))
        eq, ptr, side, gside, status, warm = self._structure(key, levels)
        J = np.concatenate([t.J for t in tasks])
        lo = np.concatenate([t.lower for t in tasks])
        up = np.concatenate([t.upper for t in tasks])
        x = np.empty(n)
        w = np.empty(lo.size)
        dropped = np.zeros(len(levels), dtype=np.int64)
        error: Exception | None = None
        try:
            code = self._kernel.solve(
                J,
                lo,
                up,
                eq,
                ptr,
                self._damping,
                self._tols,
                self._active_tol,
                MAX_ACTIVE_SET_ITERATIONS,
                side,
                gside,
                warm,
                x,
                w,
                status,
                dropped,
            )
        except Exception as exc:  # never let the fast path fail where the reference would not
            code, error = -1, exc
        if code != self._kernel.OK:
            return self._fallback(levels, self._fallback_reason(code, status, error), start)
        self.counts["kernel"] += 1
        self.counts["warm"] += warm
        bounds = self._bounds[key]
        return Solution(
            x=x,
            slacks=[w[a:b] for a, b in zip(bounds[:-1], bounds[1:], strict=True)],
            status=[_STATUS[int(c)] for c in status],
            backend=self.reference.backend,
            solve_time=time.perf_counter() - start,
            qp_calls=0,
            dropped={k: int(d) for k, d in enumerate(dropped) if d},
            extras={"kernel": "numba", "warm": warm},
        )

    def _fallback(self, levels, reason: tuple[int, str], start: float) -> Solution:
        """The reference's solve, its ``fallbacks`` naming the level the kernel gave up on."""
        level, why = reason
        self.counts["fallback"] += 1
        sol = self.reference.solve(levels)
        sol.extras["kernel"] = "fallback"
        own = sol.fallbacks.get(level)
        sol.fallbacks[level] = f"{why}; whole solve redone by the numpy reference cascade" + (
            f" ({own})" if own else ""
        )
        sol.solve_time = time.perf_counter() - start
        return sol

    def _fallback_reason(self, code: int, status: np.ndarray, error) -> tuple[int, str]:
        """``(level index as in Solution.fallbacks, why)`` of a kernel solve that failed."""
        unset = np.flatnonzero(status == 0)
        status[:] = 0  # no kept statuses from a failed solve
        if error is not None:
            message = str(error).strip()
            first = message.splitlines()[0][:120] if message else ""
            return 0, f"numba kernel raised {type(error).__name__} ({first})"
        if code == self._kernel.NOT_FINITE:
            return int(status.size), "numba kernel answer not finite"
        level = int(unset[0]) if unset.size else int(status.size)  # size: the min-norm stage
        return level, (
            f"numba kernel: active set not certified within {MAX_ACTIVE_SET_ITERATIONS} updates"
        )

    def _structure(self, key: tuple, levels: Sequence[Level]):
        """``(eq, ptr, side, gside, status, warm)`` of this structure: the kept guesses
        (``warm`` True) or, for a structure not seen (recently), fresh ones."""
        entry = self._guesses.get(key)
        if entry is not None:
            self._guesses.move_to_end(key)
            return (*entry, self.warm_start)
        _, _, _, eq, ptr = stack_rows(levels)
        entry = (
            eq,
            ptr,
            np.zeros(eq.size, dtype=np.int8),
            np.zeros((ptr.size, eq.size), np.int8),
            np.zeros(ptr.size - 1, np.int8),
        )
        self._guesses[key] = entry
        self._bounds[key] = ptr.tolist()
        if len(self._guesses) > WARM_CACHE_SIZE:
            old, _ = self._guesses.popitem(last=False)
            del self._bounds[old]
        return (*entry, False)
