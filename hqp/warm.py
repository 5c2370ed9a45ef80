"""The fast path of :class:`hqp.CascadeQP`: the compiled kernel with warm start across calls.

``CascadeQP(..., kernel="numba", warm_start=True)`` hands each solve to :class:`KernelCascade`
(docs/performance.md):

* the hierarchy's *structure* (tasks per level, each task's class and shape) is looked up in a
  cache; only a structure not kept is validated (:func:`hierarchy.validate`, the reference
  path's errors), since tasks guarantee their own arrays. Each kept structure owns the three
  buffers of :func:`hqp._kernel.solve_packed` (rows and bounds, tolerances, level pointers,
  row kinds, kept guesses and factors; :func:`hqp._kernel.layout`);
* per solve the rows reach the kernel as one ``bytes`` of the tasks' float64 arrays
  (``b"".join``: one C call, where ``np.concatenate`` costs ~0.15 µs per array), and
  :func:`hqp._kernel.solve_packed` copies them in and runs the whole cascade (closed form, then
  the certified active set) on views of the buffers: six arguments for numba's dispatch to
  type-check instead of twenty. Its answer, slacks, statuses, dropped directions and level
  cycle counts land in one fresh buffer; the :class:`Solution` reads the last four from it
  only when asked (:meth:`Solution.cascade_answer`);
* **warm start**: the active-set guesses a solve ends with are kept per *structure* (the number
  of variables, the rows per level and their kinds) and seed the next solve of that structure —
  a control loop solving the same hierarchy at every step, or the two hierarchies of a
  coordination step, each find their own. A guess only seeds the search: every answer is
  certified by its KKT conditions, so a warm solve returns the cold solve's optimum. The
  closed-form factorizations of levels whose rows (and entering nullspace) did not change are
  kept too (:mod:`hqp._closed_form`, ``keep_factors``);
* **fallback**: when the kernel cannot certify a level (or raises, or is not installed), or
  its answer is at the resolution of ``ẏ`` (the hand-over test of docs/numerics.md §5a, run
  inside the kernel call: :data:`hqp._kernel.ROUNDING`), the solve is redone by the reference
  numpy cascade on the chosen backend, so valid input never fails on the fast path either.
  ``Solution.extras["kernel"]`` says which path answered, and ``Solution.fallbacks`` names the
  level the kernel could not certify and why. A kernel answer's ``extras["resolution"]`` is
  the quantity the hand-over compares (the rounding of ``ẏ`` in row units times
  ``extras["conditioning"]``, the estimate of ``κ`` of its worst factorization).
"""

from __future__ import annotations

import copy
import operator
import time
from collections import OrderedDict
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from . import hierarchy
from .hierarchy import Level
from .numerics import ROUNDING_HANDOVER, SIGN_ROUNDINGS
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

# hqp/_kernel.py's flags and codes of solve_packed (not imported here: numba loads with it)
_WARM, _USE_MEMO, _BAD_ROWS, _NOT_FINITE, _ROUNDING, _SIGN = 1, 2, 3, 2, 4, 5
_J, _SHAPE, _LOWER, _UPPER = (operator.attrgetter(a) for a in ("J", "shape", "lower", "upper"))
#: Solution.status names by the kernel's status codes.
_STATUS_NAMES = ("", "closed-form", "active-set", "locked")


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
    """What one structure keeps between solves, in the three buffers of
    :func:`hqp._kernel.solve_packed` (:func:`hqp._kernel.layout`): rows and bounds (refilled
    each solve), tolerances, level pointers, the kept active-set guesses and statuses, the
    closed-form memo; and the level slices and status names of its solutions."""

    __slots__ = ("n", "levels", "fb", "ib", "sb", "J", "status", "memo_i", "out_size", "parts",
                 "resolution_at")  # fmt: skip

    def __init__(self, levels: Sequence[Level], n: int, tols: np.ndarray, mu: float,
                 active_tol: float, kernel, backend: str) -> None:  # fmt: skip
        _, _, _, eq, ptr = stack_rows(levels)
        M, L = int(ptr[-1]), ptr.size - 1
        f_memo, f_end, i_memo, i_end, s_end, out_size = kernel.layout(M, n, L)
        t, q, g = M * n + 2 * M, kernel.HEAD + L + 1, 2 * M + (L + 1) * M
        self.n, self.levels, self.out_size = n, L, out_size
        self.fb = np.zeros(f_end)
        self.J = self.fb[: M * n].reshape((M, n))  # the stacked rows, as the kernel copied them
        self.fb[t : t + 6] = tols
        self.fb[t + 6], self.fb[t + 7] = mu, active_tol
        self.fb[t + 8] = ROUNDING_HANDOVER  # the kernel's hand-over tests (docs/numerics.md §5a)
        self.fb[t + 9] = SIGN_ROUNDINGS
        self.ib = np.zeros(i_end, dtype=np.int64)
        self.ib[: kernel.HEAD] = (M, n, L, MAX_ACTIVE_SET_ITERATIONS)
        self.ib[kernel.HEAD : q] = ptr
        self.sb = np.zeros(s_end, dtype=np.int8)
        self.sb[:M] = eq
        self.status = self.sb[g : g + L]
        self.memo_i = self.ib[i_memo:i_end]
        bounds = (ptr + n).tolist()  # the slacks follow x in a solve's output buffer
        slices = [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
        o = n + M + L + 1  # then the level cycle counts, the statuses, the dropped directions
        self.resolution_at = o + 2 * L  # then the resolution and its conditioning factor
        self.parts = (backend, slices, slice(n + M, o), slice(o, o + L), slice(o + L, o + 2 * L),
                      _STATUS_NAMES, self.resolution_at)  # fmt: skip

    def unreadable_sign(self, out: np.ndarray) -> tuple[int, str]:
        """``(level, why)`` of a kernel answer returned as :data:`hqp._kernel.UNREADABLE_SIGN`
        (the kernel writes the row's index in the first status slot)."""
        row = int(out[self.parts[3].start])
        level = next(
            k for k, s in enumerate(self.parts[1]) if s.start - self.n <= row < s.stop - self.n
        )
        w = out[self.n + row]
        why = (
            f"numba kernel: row {row - (self.parts[1][level].start - self.n)} of the level held at"
            f" a bound with slack {w:.1e}, within its rounding: its multiplier's sign unreadable"
        )
        return level, why

    def memo_reuses(self) -> int:
        """Level closed forms answered from kept factors so far (:mod:`hqp._closed_form`)."""
        from ._closed_form import reuses

        return reuses(self.memo_i, self.levels)


def structure_key(levels) -> tuple[tuple, list[Task], list[np.ndarray]]:
    """``(key, tasks, J of each task)`` of a hierarchy, tasks in order. The key is the structure
    — the number of tasks per level, each task's class and ``J.shape`` — flat (the classes
    separate the counts from the shapes). Raises TypeError or AttributeError when ``levels``
    does not have that form (then :func:`hierarchy.validate` decides). A key the cache holds
    was built from a validated hierarchy: same task classes and shapes mean the same checks
    pass (Tasks validate their arrays at construction), so a hit needs no re-validation."""
    tasks = [t for level in levels for t in level]
    Js = list(map(_J, tasks))
    return (*map(len, levels), *map(type, tasks), *map(_SHAPE, Js)), tasks, Js


class KernelCascade:
    """Compiled cascade with warm start and reference fallback, for one :class:`CascadeQP`."""

    def __init__(self, solver: CascadeQP, warm_start: bool = True):
        from . import _kernel  # numba compiles (or loads its on-disk cache) here, not at import

        self._kernel = _kernel
        self._solve = _kernel.solve_packed
        self.reference = copy.copy(solver)
        self.reference._fast = None  # the same settings, on the numpy path
        self.warm_start = warm_start
        #: reuse the kept closed-form factorizations (hqp/_closed_form.py) with the warm start
        self.keep_factors = warm_start
        self._structures: OrderedDict[tuple, _Structure] = OrderedDict()
        self.counts = {"kernel": 0, "warm": 0, "fallback": 0}
        s = solver
        self._tols = np.array(  # the kernel's tolerances, by position (hqp/_kernel.py)
            [
                s.rank_tol,
                s.feasibility_tol,
                DUAL_TOL,
                s.numerics.roundoff_tol,
                s.active_tol,
                s.numerics.lstsq_rcond,
            ]
        )
        self._active_tol = float(s.active_tol)
        self._damping = float(s.damping)

    def solve(self, levels: Sequence[Level]) -> Solution:
        start = time.perf_counter()
        st = None
        if levels.__class__ is list or levels.__class__ is tuple:
            try:
                key, tasks, Js = structure_key(levels)
                st = self._structures.get(key)
            except (TypeError, AttributeError):  # a level that is a task, a non-task: validate
                pass
        if st is None:
            st, key, tasks, Js = self._new_structure(levels)
            warm = False
        else:
            self._structures.move_to_end(key)
            warm = self.warm_start
        arrays: list[Any] = [*Js, *map(_LOWER, tasks), *map(_UPPER, tasks)]
        try:  # the rows' bytes in one call (float64: tasks own float64 arrays)
            raw = b"".join(arrays)
        except TypeError:  # an array that is not C-contiguous
            raw = b"".join([np.ascontiguousarray(a).data for a in arrays])
        out = np.empty(st.out_size)  # x, slacks, level ticks: fresh, never rewritten
        flags = (_WARM if warm else 0) | (_USE_MEMO if self.keep_factors else 0)
        try:
            code = self._solve(raw, st.fb, st.ib, st.sb, out, flags)
        except Exception as exc:  # never let the fast path fail where the reference would not
            reason = self._fallback_reason(-1, st.status, exc)
            return self._fallback(levels, reason, start)
        if code:
            if code == _ROUNDING:  # docs/numerics.md §5a; the kept statuses stay (as before)
                r, cond = out[st.resolution_at], out[st.resolution_at + 1]
                why = (
                    f"numba kernel answer at the resolution of ẏ (rounding {r / cond:.1e} × "
                    f"conditioning {cond:.1e} = {r:.1e})"
                )
                return self._fallback(levels, (int(st.status.size), why), start)
            if code == _SIGN:
                return self._fallback(levels, st.unreadable_sign(out), start)
            return self._fallback(levels, self._fallback_reason(code, st.status, None), start)
        counts = self.counts
        counts["kernel"] += 1
        counts["warm"] += warm
        sol = Solution.cascade_answer(out[: st.n], out, st.parts, warm)
        sol.solve_time = time.perf_counter() - start
        return sol

    def memo_reuses(self) -> int:
        """Level closed forms of the kept structures answered from kept factorizations."""
        return sum(st.memo_reuses() for st in self._structures.values())

    def _new_structure(self, levels: Sequence[Level]):
        """Validate a hierarchy of a structure not kept (the public errors for bad input) and
        keep its :class:`_Structure`, least recently used dropped first: ``(structure, key,
        tasks, J of each task)``."""
        n = hierarchy.validate(levels)
        key, tasks, Js = structure_key(levels)
        st = self._structures.get(key)  # a hierarchy given as another kind of sequence
        if st is None:
            st = _Structure(levels, n, self._tols, self._damping, self._active_tol, self._kernel,
                            self.reference.backend)  # fmt: skip
            self._structures[key] = st
            if len(self._structures) > WARM_CACHE_SIZE:
                self._structures.popitem(last=False)
        return st, key, tasks, Js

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
        if code == _NOT_FINITE:
            return int(status.size), "numba kernel answer not finite"
        if code == _BAD_ROWS:
            return 0, "numba kernel: a task's bounds are not of its number of rows"
        level = int(unset[0]) if unset.size else int(status.size)  # size: the min-norm stage
        return level, (
            f"numba kernel: active set not certified (at most {MAX_ACTIVE_SET_ITERATIONS} updates)"
        )
