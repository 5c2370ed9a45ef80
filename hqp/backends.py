"""QP backends through :mod:`qpsolvers`, with tolerances set on purpose.

Every level QP of the cascade is small and dense (≤ 13 + m variables for a UVMS). Default
tolerances of first-order and proximal solvers are far too loose for per-level optimality
(OSQP ~1e-4, ProxQP ~1e-3 by default), so each backend gets an explicit preset below. Active-set
solvers (quadprog, DAQP) are exact up to round-off; their presets only bound iterations and
set feasibility tolerances well below the cascade's own thresholds.
"""

from __future__ import annotations

import warnings

import numpy as np
import qpsolvers
from scipy import sparse

from .errors import BackendError, UnknownBackendError

#: Explicit settings per backend (passed to :func:`qpsolvers.solve_problem`).
BACKEND_SETTINGS: dict[str, dict] = {
    # ADMM: tight tolerances; an iterate stopped by the iteration budget is still accepted when
    # hqp's own polish certifies it (see `polish`). OSQP's polishing stays off: OSQP 1.x
    # prints "Polishing not needed" on every solve without an active set whatever `verbose` says
    # (osqp/osqp#785), and its acceptance test can keep a worse polished point (osqp/osqp#790).
    # 1e-9 is the tightest that still converges on the LexLS problem (bounds of 1e12); an
    # iterate stopped by the 20 000-iteration budget is polished and certified by the cascade
    # or replaced by its exact fallback (hqp.level_qp), so a larger budget only costs time.
    "osqp": {
        "eps_abs": 1e-9,
        "eps_rel": 1e-9,
        "polishing": False,
        "max_iter": 20_000,
        "adaptive_rho": True,
        "raise_error": False,  # failures are reported as BackendError by hqp
    },
    # Proximal augmented Lagrangian: default eps_abs is 1e-3 in qpsolvers; 1e-10 still left x
    # ~2e-6 off on small well-posed level QPs, 1e-12 brings it to ~2e-7. (Its duality-gap
    # criterion is tighter still, but with LexLS's 1e12 bounds it never closes.) 1 000
    # iterations: past that ProxQP ran for tens of seconds on near-singular levels, and an
    # unfinished answer is polished or replaced by the cascade's exact fallback anyway.
    "proxqp": {"eps_abs": 1e-9, "eps_rel": 0.0, "max_iter": 1_000, "backend": "dense"},
    # Dual active set (Goldfarb-Idnani): exact, no tolerance to set.
    "quadprog": {},
    # Primal-dual active set: feasibility tolerances well below the cascade's FEASIBILITY_TOL,
    # and zero_tol (default 1e-11) below the cascade's REGULARIZATION: with the default, DAQP
    # rounds the ε-regularised curvature away and lands 1e-8..1e-6 off the level optimum.
    "daqp": {"primal_tol": 1e-12, "dual_tol": 1e-12, "zero_tol": 1e-14, "iter_limit": 1000},
    # Interior-point and other solvers, if installed: tight, documented stopping criteria.
    "clarabel": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
    "piqp": {"eps_abs": 1e-10, "eps_rel": 1e-10},
    "highs": {"dual_feasibility_tolerance": 1e-10, "primal_feasibility_tolerance": 1e-10},
    "ecos": {"abstol": 1e-10, "reltol": 1e-10, "feastol": 1e-10},
    "cvxopt": {"abstol": 1e-10, "reltol": 1e-10, "feastol": 1e-10},
    "scs": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iters": 200_000},
    "qpalm": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100_000},
}

#: Cascade numerics per backend: ``(regularization ε, proximal refinements)`` of each level QP
#: (see :mod:`hqp.cascade`). quadprog needs a positive-definite Hessian, hence ε > 0, and is
#: exact enough to take ε = 1e-12 in one solve (bias ≤ ~3e-9 on the worst test stack); DAQP
#: works on the dual through the inverse Hessian and declares feasible QPs infeasible below
#: ε ≈ 1e-8, so it gets 1e-8 with two refinements to remove the bias; ProxQP accepts a
#: semi-definite Hessian, so it needs neither; OSQP's ~1e-9 answers gain from one refinement.
CASCADE_NUMERICS: dict[str, tuple[float, int]] = {
    "quadprog": (1e-12, 0),
    "daqp": (1e-8, 2),
    "osqp": (1e-10, 1),
    "proxqp": (0.0, 0),
}
#: Numerics for any other backend.
DEFAULT_CASCADE_NUMERICS: tuple[float, int] = (1e-10, 1)

#: User-facing aliases: ``proxsuite`` is the package, ``proxqp`` its qpsolvers name.
ALIASES = {"proxsuite": "proxqp"}

#: Backends the project tests and benchmarks by default (when installed).
PREFERRED_BACKENDS = ("osqp", "proxqp", "daqp", "quadprog")


def available_backends() -> list[str]:
    """Names of the installed qpsolvers backends, in qpsolvers' order."""
    return list(qpsolvers.available_solvers)


def resolve_backend(name: str) -> str:
    """Canonical qpsolvers name of ``name``; :class:`UnknownBackendError` lists the installed."""
    canonical = ALIASES.get(name, name)
    if canonical not in qpsolvers.available_solvers:
        installed = ", ".join(available_backends()) or "none"
        raise UnknownBackendError(
            f"unknown or uninstalled QP backend {name!r}; installed backends: {installed}"
        )
    return canonical


def solve_dense_qp(P, q, M, lower, upper, backend: str, settings: dict, level: int) -> np.ndarray:
    """Solve ``min ½xᵀPx + qᵀx s.t. lower ≤ M x ≤ upper``; :class:`BackendError` on failure.

    DAQP takes two-sided rows natively (through qpsolvers it would see each as two opposite
    one-sided rows, a degenerate pair its active-set method may declare infeasible); every other
    backend goes through :func:`qpsolvers.solve_problem` with ``G x ≤ h`` built from the finite
    sides.
    """
    P, q, M, lower, upper = _equilibrate(P, q, M, lower, upper)
    try:
        if backend == "daqp":
            x = _solve_daqp(P, q, M, lower, upper, settings, level)
        else:
            x = _solve_qpsolvers(P, q, M, lower, upper, backend, settings, level)
    except BackendError:
        raise
    except Exception as exc:  # backends raise their own types; report them as ours
        raise BackendError(
            f"level {level}: backend {backend!r} raised {type(exc).__name__}: {exc}",
            level=level,
            backend=backend,
        ) from exc
    if not np.all(np.isfinite(x)):
        raise BackendError(
            f"level {level}: backend {backend!r} returned a non-finite solution",
            level=level,
            backend=backend,
        )
    return x


#: Backends whose answer varies in its last bits between identical calls (ProxQP: up to ~5e-11
#: on the same inputs, in one process). The cascade uses their answers as certified optima but
#: never as a start of its own active set (hqp/level_qp.py), so that ẏ stays bit-identical.
NONDETERMINISTIC_BACKENDS = frozenset({"proxqp"})

#: Active-set backends: an answer they do not flag as found is not a useful guess.
EXACT_BACKENDS = frozenset({"quadprog", "daqp", "qpoases"})


def _equilibrate(P, q, M, lower, upper):
    """Unit-norm constraint rows: the feasible set is unchanged, but backends' tolerances and
    infeasibility tests no longer see rows of norm 1e-6 next to rows of norm 1 (ProxQP declared
    such feasible QPs infeasible)."""
    if M.shape[0]:
        norms = np.linalg.norm(M, axis=1)
        M, lower, upper = M / norms[:, None], lower / norms, upper / norms
    return P, q, M, lower, upper


#: DAQP's encoding of an absent bound.
DAQP_INFINITY = 1e30


def daqp_rows(M, lower, upper, n: int, sense: int = 0):
    """``(A, bupper, blower, sense)`` of two-sided rows ``lower ≤ M x ≤ upper`` as DAQP takes
    them (contiguous float64, ±:data:`DAQP_INFINITY` for an absent bound; ``sense`` 0 for
    constraints, 8 for DAQP's hierarchical soft rows). Fresh arrays: DAQP may modify them."""
    A = np.ascontiguousarray(M, dtype=float) if M.shape[0] else np.zeros((0, n))
    bu = np.where(np.isfinite(upper), upper, DAQP_INFINITY).astype(float)
    bl = np.where(np.isfinite(lower), lower, -DAQP_INFINITY).astype(float)
    return A, bu, bl, np.full(A.shape[0], sense, dtype=np.intc)


def _solve_daqp(P, q, M, lower, upper, settings, level) -> np.ndarray:
    import daqp

    A, bu, bl, sense = daqp_rows(M, lower, upper, q.size)
    x, _, exitflag, _ = daqp.solve(np.ascontiguousarray(P), q, A, bu, bl, sense, **settings)
    if exitflag <= 0:
        raise BackendError(
            f"level {level}: backend 'daqp' found no solution (exitflag {exitflag})",
            level=level,
            backend="daqp",
        )
    return np.asarray(x, dtype=float)


def _solve_qpsolvers(P, q, M, lower, upper, backend, settings, level) -> np.ndarray:
    has_up, has_lo = np.isfinite(upper), np.isfinite(lower)
    G = np.vstack([M[has_up], -M[has_lo]])
    h = np.concatenate([upper[has_up], -lower[has_lo]])
    G_arg = G if G.shape[0] else None  # no inequality rows: None, as qpsolvers expects
    h_arg = h if G.shape[0] else None
    P_arg = P
    if backend == "osqp":  # OSQP wants CSC matrices; converting here avoids a warning per solve
        P_arg = sparse.csc_matrix(P)
        G_arg = None if G_arg is None else sparse.csc_matrix(G_arg)
    problem = qpsolvers.Problem(P_arg, q, G_arg, h_arg)
    with warnings.catch_warnings():  # a failure is reported below, as a BackendError
        warnings.simplefilter("ignore")
        sol = qpsolvers.solve_problem(problem, solver=backend, **settings)
    x = None if sol.x is None else np.asarray(sol.x, dtype=float)
    # An iterate that stopped short (iteration limit, "inaccurate") is still returned: the
    # cascade polishes every answer and keeps it only when its KKT certificate holds
    # (hqp.active_set), so an uncertified answer is never used silently.
    if x is not None and np.all(np.isfinite(x)) and (sol.found or backend not in EXACT_BACKENDS):
        return x
    raise BackendError(
        f"level {level}: backend {backend!r} found no solution (status: {_status(sol)})",
        level=level,
        backend=backend,
    )


def _status(sol) -> str:
    info = (sol.extras or {}).get("info") if hasattr(sol, "extras") else None
    status = getattr(info, "status", None) if info is not None else None
    return str(status) if status is not None else ("found" if sol.found else "not found")
