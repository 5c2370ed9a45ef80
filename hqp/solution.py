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
        """The compiled cascade's answer (hqp/warm.py): no QP call, no fallback, no level times
        or active sets (docs/performance.md). ``w`` is the stacked slack vector of every row and
        ``slices`` cut it into the levels' ``slacks``, on first read (a control loop reads
        ``x`` only; the caller hands ``w`` over and never writes it again).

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
            "_stacked_slacks": (w, slices),
        }
        return sol


class _KernelSolution(Solution):
    """A :meth:`Solution.kernel_answer`: ``slacks`` cut from the stacked slack vector when first
    read, then kept like any field."""

    def __getattr__(self, name: str):
        # called only for attributes the instance does not hold: ``slacks`` before its first read
        stacked = self.__dict__.get("_stacked_slacks") if name == "slacks" else None
        if stacked is None:
            raise AttributeError(name)
        w, slices = stacked
        slacks = self.__dict__["slacks"] = [w[s] for s in slices]
        return slacks
