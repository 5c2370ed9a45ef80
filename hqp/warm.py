"""The fast path of :class:`hqp.CascadeQP`: the compiled kernel with warm start across calls.

``CascadeQP(..., kernel="numba", warm_start=True)`` hands each solve to :class:`KernelCascade`
(docs/performance.md):

* the hierarchy's *structure* (per level, each task's class and shape) is looked up in a cache;
  only a structure not kept is validated (:func:`hierarchy.validate`, the reference path's
  errors), since tasks guarantee their own arrays. Each kept structure owns row buffers ``J``,
  bounds and row kinds (equality / ``l = u`` / inequality / free), filled in place per solve;
* :func:`hqp._kernel.solve` runs the whole cascade (closed form, then the certified active set);
* **warm start**: the active-set guesses a solve ends with are kept per *structure* (the number
  of variables, the rows per level and their kinds) and seed the next solve of that structure —
  a control loop solving the same hierarchy at every step, or the two hierarchies of a
  coordination step, each find their own. A guess only seeds the search: every answer is
  certified by its KKT conditions, so a warm solve returns the cold solve's optimum. The
  closed-form factorizations of levels whose rows (and entering nullspace) did not change are
  kept too (:mod:`hqp._closed_form`, ``keep_factors``);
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
from .numerics import ROUNDING_HANDOVER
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


class _Structure:
    """What one structure keeps between solves: its row kinds and level pointers, the kept
    active-set guesses and statuses, and preallocated row buffers filled in place each solve."""

    __slots__ = ("n", "eq", "ptr", "side", "gside", "status", "dropped", "slices", "names",
                 "J", "lo_up", "lo", "up", "memo_f", "memo_i")  # fmt: skip

    def __init__(self, levels: Sequence[Level], n: int):
        from ._closed_form import memo_sizes  # numba: loaded with the kernel, not at import

        _, _, _, eq, ptr = stack_rows(levels)
        rows, L = int(ptr[-1]), ptr.size - 1
        self.n = n
        self.eq, self.ptr = eq, ptr
        self.side = np.zeros(rows, dtype=np.int8)
        self.gside = np.zeros((L + 1, rows), np.int8)
        self.status = np.zeros(L, np.int8)
        self.dropped = np.zeros(L, dtype=np.int64)
        bounds = ptr.tolist()
        self.slices = [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
        self.names: dict[bytes, tuple[str, ...]] = {}  # status codes → Solution.status
        self.J = np.empty((rows, n))
        self.lo_up = np.empty(2 * rows)  # [lower; upper], filled by one concatenation
        self.lo, self.up = self.lo_up[:rows], self.lo_up[rows:]
        floats, ints = memo_sizes(rows, n, L)  # the kept closed-form factors (hqp/_closed_form)
        self.memo_f = np.zeros(floats)
        self.memo_i = np.zeros(ints, dtype=np.int64)

    def memo_reuses(self) -> int:
        """Level closed forms answered from kept factors so far (:mod:`hqp._closed_form`)."""
        from ._closed_form import reuses

        return reuses(self.memo_i, self.ptr.size - 1)

    def status_names(self) -> list[str]:
        codes = self.status.tobytes()
        names = self.names.get(codes)
        if names is None:
            names = self.names[codes] = tuple(_STATUS[int(c)] for c in self.status)
        return list(names)


def structure_key(levels) -> tuple | None:
    """The structure of a hierarchy given as a list (or tuple) of levels — per level, each
    task's class and shape — or None when ``levels`` does not have that form (then
    :func:`hierarchy.validate` decides). A key the cache holds was built from a validated
    hierarchy: same task classes and shapes mean the same checks pass (Tasks validate their
    arrays at construction), so a hit needs no re-validation."""
    if levels.__class__ is not list and levels.__class__ is not tuple:
        return None
    try:
        return tuple([tuple([(t.__class__, t.J.shape) for t in level]) for level in levels])
    except (AttributeError, TypeError):  # a level that is a task, a non-task: validate names it
        return None


class KernelCascade:
    """Compiled cascade with warm start and reference fallback, for one :class:`CascadeQP`."""

    def __init__(self, solver: CascadeQP, warm_start: bool = True):
        from . import _kernel  # numba compiles (or loads its on-disk cache) here, not at import
        from ._linalg import row_rounding

        self._kernel = _kernel
        self._row_rounding = row_rounding
        self.reference = copy.copy(solver)
        self.reference._fast = None  # the same settings, on the numpy path
        self.warm_start = warm_start
        #: reuse the kept closed-form factorizations (hqp/_closed_form.py) with the warm start
        self.keep_factors = warm_start
        self._structures: OrderedDict[tuple, _Structure] = OrderedDict()
        self.counts = {"kernel": 0, "warm": 0, "fallback": 0}
        s = solver
        self._tols = np.array(  # the kernel's tolerances, by position (hqp/_kernel.py)
            [s.rank_tol, s.feasibility_tol, DUAL_TOL, s.numerics.roundoff_tol, s.active_tol,
             s.numerics.lstsq_rcond]
        )
        self._active_tol = float(s.active_tol)
        self._damping = float(s.damping)

    def solve(self, levels: Sequence[Level]) -> Solution:
        start = time.perf_counter()
        key = structure_key(levels)
        st = self._structures.get(key) if key is not None else None
        if key is None or st is None:
            st, key = self._new_structure(levels)
            warm = False
        else:
            self._structures.move_to_end(key)
            warm = self.warm_start
        tasks = [t for level in levels for t in level]
        J, lo, up = st.J, st.lo, st.up
        np.concatenate([t.J for t in tasks], out=J)
        np.concatenate([t.lower for t in tasks] + [t.upper for t in tasks], out=st.lo_up)
        x = np.empty(st.n)
        w = np.empty(lo.size)
        try:
            code, dropped = self._kernel.solve(
                J, lo, up, st.eq, st.ptr, self._damping, self._tols, self._active_tol,
                MAX_ACTIVE_SET_ITERATIONS, st.side, st.gside, warm, x, w, st.status, st.dropped,
                st.memo_f, st.memo_i, self.keep_factors,
            )  # fmt: skip
        except Exception as exc:  # never let the fast path fail where the reference would not
            reason = self._fallback_reason(-1, st.status, exc)
            return self._fallback(levels, reason, start)
        if code != self._kernel.OK:
            return self._fallback(levels, self._fallback_reason(code, st.status, None), start)
        rounding = self._row_rounding(J, x)  # docs/numerics.md §5a
        if rounding > ROUNDING_HANDOVER:
            why = f"numba kernel answer at the resolution of ẏ (rounding {rounding:.1e})"
            return self._fallback(levels, (int(st.status.size), why), start)
        counts = self.counts
        counts["kernel"] += 1
        counts["warm"] += warm
        sol = Solution.kernel_answer(
            x,
            w,
            st.slices,
            st.status_names(),
            self.reference.backend,
            {k: int(d) for k, d in enumerate(st.dropped.tolist()) if d} if dropped else {},
            {"kernel": "numba", "warm": warm},
        )
        sol.solve_time = time.perf_counter() - start
        return sol

    def memo_reuses(self) -> int:
        """Level closed forms of the kept structures answered from kept factorizations."""
        return sum(st.memo_reuses() for st in self._structures.values())

    def _new_structure(self, levels: Sequence[Level]) -> tuple[_Structure, tuple]:
        """Validate a hierarchy of a structure not kept (the public errors for bad input) and
        keep its :class:`_Structure`, least recently used dropped first."""
        n = hierarchy.validate(levels)
        key = tuple(tuple((t.__class__, t.J.shape) for t in level) for level in levels)
        st = self._structures.get(key)  # a hierarchy given as another kind of sequence
        if st is None:
            st = self._structures[key] = _Structure(levels, n)
            if len(self._structures) > WARM_CACHE_SIZE:
                self._structures.popitem(last=False)
        return st, key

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
