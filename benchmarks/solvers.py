"""The solvers a benchmark compares: names, validation, probing and the optimality reference.

Solver names are those of :mod:`hqp.scenarios.solvers` (``icat``, ``cascade[:<backend>]``,
``cascade-exact[:<backend>]``; ``cascade`` alone means ``cascade:quadprog`` and ``proxsuite`` is
accepted for ``proxqp``). The default set is iCAT
plus the cascade on every installed backend among :data:`hqp.backends.PREFERRED_BACKENDS`, plus
any other installed qpsolvers backend that solves the probe hierarchy of :func:`probe_backend`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from hqp.scenarios.solvers import parse

import hqp
from hqp.backends import PREFERRED_BACKENDS
from hqp.protocol import HierarchySolver


class BenchError(hqp.HqpError, ValueError):
    """A benchmark cannot run as asked (message says why and what is available)."""


class UnknownSolverError(BenchError):
    """A solver name is not ``icat`` nor ``cascade:<installed backend>``."""


#: Accuracy a backend must reach on the probe hierarchy to be benchmarked by default.
PROBE_TOL = 1e-6


def canonical(name: str) -> str:
    """Canonical solver name (:func:`hqp.scenarios.solvers.parse`, the one parser of solver
    names); :class:`UnknownSolverError` listing the valid ones otherwise."""
    try:
        return parse(name).label
    except hqp.UnknownBackendError as exc:
        backend = str(name).partition(":")[2]
        raise UnknownSolverError(
            f"unknown solver {name!r}: QP backend {backend!r} is not installed; "
            f"valid solvers: {', '.join(valid_names())}"
        ) from exc
    except hqp.HqpError as exc:
        raise UnknownSolverError(
            f"unknown solver {name!r}; valid solvers: {', '.join(valid_names())} (icat, "
            "cascade:<backend> or cascade-exact:<backend> with an installed qpsolvers backend)"
        ) from exc


def valid_names() -> list[str]:
    backends = hqp.available_backends()
    return ["icat"] + [f"{k}:{b}" for k in ("cascade", "cascade-exact") for b in backends]


def make(name: str) -> HierarchySolver:
    """A fresh solver object for a solver name, as missions build it (the damped cascade for
    ``cascade:``, see :data:`hqp.scenarios.solvers.MISSION_DAMPING`)."""
    return parse(canonical(name)).make()


def backend_of(name: str) -> str | None:
    return parse(name).backend


def is_cascade(name: str) -> bool:
    return parse(name).method == "cascade"


# -- probe ----------------------------------------------------------------------------------------
def probe_hierarchy() -> tuple[list, np.ndarray]:
    """A 4-variable hierarchy with an active bound and rank-deficient levels, and its answer.

    L1 ``x0 ≤ 0.2``; L2 ``x0 + x1 = 1`` stated twice (rank 1); L3 the conflicting ``x2 = 0.5`` and
    ``x2 = 0.3`` (least squares 0.4); the final minimum norm picks ``x0 = 0.2`` and ``x3 = 0``.
    """
    levels = [
        [hqp.Inequality([[1.0, 0, 0, 0]], upper=[0.2], name="bound")],
        [hqp.Equality([[1.0, 1, 0, 0], [2.0, 2, 0, 0]], [1.0, 2.0], name="sum")],
        [hqp.Equality([[0, 0, 1.0, 0], [0, 0, 1.0, 0]], [0.5, 0.3], name="conflict")],
    ]
    return levels, np.array([0.2, 0.8, 0.4, 0.0])


def probe_backend(backend: str) -> str | None:
    """``None`` when the cascade on ``backend`` solves the probe; else the reason it does not."""
    levels, expected = probe_hierarchy()
    try:
        x = hqp.CascadeQP(backend=backend).solve(levels).x
    except Exception as exc:  # any backend failure disqualifies it; report, never crash
        return f"{type(exc).__name__}: {exc}"
    err = float(np.max(np.abs(x - expected)))
    if not err <= PROBE_TOL:
        return f"inaccurate on the probe hierarchy (max error {err:.1e} > {PROBE_TOL:g})"
    return None


@dataclass
class SolverSelection:
    solvers: list[str]
    skipped: dict[str, str] = field(default_factory=dict)  # backend -> reason


def default_solvers() -> SolverSelection:
    """iCAT, the cascade on every preferred installed backend and other backends that pass,
    and the undamped ``cascade-exact`` on quadprog: what the missions' damping costs."""
    installed = hqp.available_backends()
    solvers, skipped = ["icat"], {}
    for backend in PREFERRED_BACKENDS:
        if backend in installed:
            solvers.append(f"cascade:{backend}")
    if "quadprog" in installed:
        solvers.append("cascade-exact:quadprog")
    for backend in installed:
        if backend in PREFERRED_BACKENDS:
            continue
        reason = probe_backend(backend)
        if reason is None:
            solvers.append(f"cascade:{backend}")
        else:
            skipped[backend] = reason
    return SolverSelection(solvers, skipped)


def select(names: list[str] | None) -> SolverSelection:
    """Validate ``names`` (all of them, before anything runs), or the default set."""
    if not names:
        return default_solvers()
    out = []
    for name in names:
        c = canonical(name)
        if c not in out:
            out.append(c)
    return SolverSelection(out)


# -- the optimality reference -------------------------------------------------------------------
def reference_for(name: str):
    """``(label, solver)`` of an independent accurate reference for ``name``'s optimality gaps.

    The cascade on quadprog (exact active set) for every solver except ``cascade:quadprog``,
    which is checked against the cascade on ProxQP (tolerance 1e-10). DAQP's hierarchical mode is
    not used: it is unreliable on the rank-deficient stacks these hierarchies produce. Returns
    ``(None, None)`` when no other accurate backend is installed.
    """
    chain = references_for(name)
    return chain[0] if chain else (None, None)


def references_for(name: str) -> list[tuple[str, object]]:
    """The reference and its fallback: the cascade on the first two installed backends of
    quadprog, proxqp, daqp other than ``name``'s own. The fallback is consulted only at steps
    where the solver's answer beats the first reference (so the reference cannot be exact)."""
    installed = hqp.available_backends()
    own = backend_of(name)
    backends = [b for b in ("quadprog", "proxqp", "daqp") if b in installed and b != own]
    return [(f"cascade:{b}", hqp.CascadeQP(backend=b)) for b in backends[:2]]
