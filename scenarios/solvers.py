"""Solver names, parsed once: ``icat``, ``cascade[:BACKEND]``, ``cascade-exact[:BACKEND]``.

``cascade`` is the missions' cascaded QP, damped on equality levels (:data:`MISSION_DAMPING`);
``cascade-exact`` is the undamped cascade (the exact lexicographic answer at every step); the
backend defaults to :data:`DEFAULT_BACKEND` and takes the aliases of :func:`hqp.backends.
resolve_backend` (``proxsuite`` → ``proxqp``). ``hqp run``, the simulator and ``hqp bench`` all
read names through :func:`parse`, and label runs with :attr:`SolverName.label`.
"""

from __future__ import annotations

from dataclasses import dataclass

import hqp
from hqp.backends import resolve_backend
from hqp.protocol import HierarchySolver

#: Damping μ of the cascaded QP in missions (see :class:`hqp.CascadeQP`): equality levels
#: minimise ``‖w‖² + μ‖Δẏ‖²``, capping the gain from a task rate to ẏ at 1/(2√μ) ≈ 16 near a
#: singularity, as iCAT's regularisation does. Without it the cascade follows an unreachable
#: tool goal into the arm's singularity (q5-4-no-distance: joint rates ~10³ rad/s) and
#: chatters when a joint limit leaves the tool task a singular arm (q7).
MISSION_DAMPING = 1e-3
#: The cascade's backend when a name gives none.
DEFAULT_BACKEND = "quadprog"
#: The missions' solvers: the compiled fast paths (hqp.icat_fast, CascadeQP(kernel="numba"));
#: a ``-ref`` suffix names the readable numpy references they are tested against.
KINDS = ("icat", "cascade", "cascade-exact")
REF_SUFFIX = "-ref"


@dataclass(frozen=True)
class SolverName:
    """A parsed solver name: its kind and, for the cascade, its canonical backend."""

    kind: str  # one of KINDS
    backend: str | None = None  # canonical qpsolvers name; None for iCAT
    reference: bool = False  # the numpy reference instead of the compiled fast path

    @property
    def label(self) -> str:
        """Canonical name, backend included: ``icat``, ``cascade:quadprog``, …"""
        kind = self.kind + (REF_SUFFIX if self.reference else "")
        return kind if self.backend is None else f"{kind}:{self.backend}"

    @property
    def method(self) -> str:
        """``icat`` or ``cascade`` (the damped and the exact cascade are one method)."""
        return "icat" if self.backend is None else "cascade"

    @property
    def damping(self) -> float:
        """The cascade's damping μ (0 for iCAT and ``cascade-exact``)."""
        return MISSION_DAMPING if self.kind == "cascade" else 0.0

    def make(self) -> HierarchySolver:
        """A fresh solver object, as missions build it."""
        if self.backend is None:
            if self.reference:
                return hqp.ICAT()
            from hqp.icat_fast import FastICAT

            return FastICAT()
        kernel = "numpy" if self.reference else "numba"
        return hqp.CascadeQP(backend=self.backend, damping=self.damping, kernel=kernel)


def parse(name: str) -> SolverName:
    """Parse ``name``; :class:`hqp.ConfigurationError` naming the valid forms otherwise
    (:class:`hqp.UnknownBackendError` for a backend that is not installed)."""
    text = str(name).strip()
    kind, _, backend = text.partition(":")
    reference = kind.endswith(REF_SUFFIX)
    kind = kind.removesuffix(REF_SUFFIX)
    if kind == "icat" and not backend:
        return SolverName("icat", reference=reference)
    if kind not in KINDS[1:]:
        raise hqp.ConfigurationError(
            f"unknown solver {name!r}; use icat, cascade[:BACKEND] or cascade-exact[:BACKEND]"
            f" (a {REF_SUFFIX!r} suffix runs the numpy reference, e.g. cascade-ref:daqp)"
        )
    return SolverName(kind, resolve_backend(backend or DEFAULT_BACKEND), reference)


def make_solver(name: str) -> HierarchySolver:
    """The solver named ``name`` (see :func:`parse`), as missions build it."""
    return parse(name).make()
