"""The result of a hierarchical solve."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Solution:
    """Solution ``x = ẏ`` of a hierarchy with its per-level slacks.

    Attributes:
        x: the control vector (n,).
        slacks: one array per level, the slack rows ``w_k`` in task-row order (equality rows
            ``J x − b``; inequality rows ``J x`` minus its projection on ``[lower, upper]``).
        status: one string per level: ``"closed-form"`` (solved without a QP: least squares in
            the locked nullspace, or the level was already satisfied), ``"qp"`` (a backend QP),
            ``"locked"`` (no freedom left) or ``"icat"``.
        backend: the QP backend name, or ``"icat"``.
        solve_time: wall time of the whole solve (s).
        qp_calls: number of backend QPs solved.
        fallbacks: level index (0-based, as ``slacks``; ``len(slacks)`` is the final
            minimum-norm stage) → why that level did not take the backend's certified answer
            and which exact path replaced it (docs/numerics.md). Empty when none was needed.
        dropped: level index → number of directions whose singular value (of row-normalised
            rows) fell below ``CascadeNumerics.rank_tol`` and was treated as zero at that level
            (round-off zeros below ``roundoff_tol`` are not counted).
        level_times: wall time of each level (s), one entry per level.
        active_sets: per level, the indices (task-row order) of that level's inequality rows
            active at the optimum: at one of their bounds or beyond it.
        extras: free-form information for callers.
    """

    x: np.ndarray
    slacks: list[np.ndarray]
    status: list[str]
    backend: str
    solve_time: float = 0.0
    qp_calls: int = 0
    fallbacks: dict[int, str] = field(default_factory=dict)
    dropped: dict[int, int] = field(default_factory=dict)
    level_times: list[float] = field(default_factory=list)
    active_sets: list[np.ndarray] = field(default_factory=list)
    extras: dict = field(default_factory=dict)

    @property
    def residuals(self) -> list[float]:
        """Per-level squared slack norms ``‖w_k‖²``."""
        return [float(w @ w) for w in self.slacks]

    @classmethod
    def kernel_answer(
        cls,
        x: np.ndarray,
        w: np.ndarray,
        slices: list[slice],
        status: list[str],
        backend: str,
        dropped: dict[int, int],
        extras: dict,
    ) -> Solution:
        """A compiled kernel's answer (hqp/icat_fast.py): no QP call, no fallback, no level
        times or active sets (docs/performance.md). ``w[s]`` for ``s`` in ``slices`` are the
        levels' ``slacks``, cut on first read (a control loop reads ``x`` only; the caller hands
        ``w`` over and never writes it again).

        The same fields as :meth:`__init__` sets, given at once: the dataclass ``__init__``
        (eleven fields, three default factories) costs ~1 µs, and the per-level slices ~2 µs, a
        fifth of a small solve's Python overhead."""
        sol = object.__new__(_KernelSolution)
        sol.__dict__ = {
            "x": x,
            "status": status,
            "backend": backend,
            "solve_time": 0.0,
            "qp_calls": 0,
            "fallbacks": {},
            "dropped": dropped,
            "level_times": [],
            "active_sets": [],
            "extras": extras,
            "_lazy": ("kernel", (w, slices)),
        }
        return sol

    @classmethod
    def cascade_answer(cls, x: np.ndarray, out: np.ndarray, parts: tuple, warm: bool) -> Solution:
        """The compiled cascade's answer (hqp/warm.py): ``x`` (a view of ``out``) and the fields
        a control loop reads (``backend``, ``qp_calls``, ``fallbacks``, ``active_sets``, empty);
        ``slacks``, ``status``, ``dropped``, ``level_times`` and ``extras`` are read from the
        solve's output buffer ``out`` on first access (:func:`hqp._kernel.layout`: ``x``, the
        stacked slacks, the level cycle counts, the status codes, the dropped directions), by
        ``parts = (backend, slack slices, ticks slice, status slice, dropped slice, status
        names, index of the resolution and its conditioning factor)``. ``out`` is the solve's
        own (never rewritten), so reading late reads the answer's values."""
        sol = object.__new__(_KernelSolution)
        sol.__dict__ = {
            "x": x,
            "backend": parts[0],
            "solve_time": 0.0,
            "qp_calls": 0,
            "fallbacks": {},
            "active_sets": [],
            "_lazy": ("cascade", (out, parts, warm)),
        }
        return sol


class _KernelSolution(Solution):
    """A :meth:`Solution.kernel_answer` or :meth:`Solution.cascade_answer`: some fields computed
    when first read (:data:`_LAZY`), then kept like any field."""

    def __getattr__(self, name: str):
        # called only for attributes the instance does not hold: the lazy fields before their
        # first read (any other name raises as usual)
        d = self.__dict__
        kind, args = d.get("_lazy", ("", ()))
        field = _LAZY[kind].get(name) if kind else None
        if field is None:
            raise AttributeError(name)
        d[name] = value = field(*args)
        return value


def _dropped(out: np.ndarray, parts: tuple, warm: bool) -> dict[int, int]:
    return {k: int(c) for k, c in enumerate(out[parts[4]].tolist()) if c}


#: The fields computed on first read, by answer kind and name, from the arguments the answer
#: keeps (by name, so that a solution pickles): a :meth:`Solution.kernel_answer` keeps the stacked
#: slacks and the level slices; a :meth:`Solution.cascade_answer` its output buffer.
_LAZY: dict[str, dict] = {
    "kernel": {"slacks": lambda w, slices: [w[s] for s in slices]},
    "cascade": {
        "slacks": lambda out, parts, warm: [out[s] for s in parts[1]],
        "level_times": lambda out, parts, warm: _level_times(out[parts[2]]),
        "status": lambda out, parts, warm: [parts[5][int(c)] for c in out[parts[3]].tolist()],
        "dropped": _dropped,
        "extras": lambda out, parts, warm: {
            "kernel": "numba",
            "warm": warm,
            "resolution": float(out[parts[6]]),
            "conditioning": float(out[parts[6] + 1]),
        },
    },
}


def _level_times(ticks: np.ndarray) -> list[float]:
    """Seconds per level (then the minimum-norm stage) from the kernel's cycle counts; empty
    where the counter does not run (:func:`hqp._clock.seconds_per_tick`)."""
    from ._clock import seconds_per_tick  # numba: only for a caller reading level times

    per_tick = seconds_per_tick()
    return [] if per_tick is None else [c * per_tick for c in ticks.tolist()]
