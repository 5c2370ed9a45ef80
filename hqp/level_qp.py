"""One level QP of the cascade, posed in the level's own well-conditioned basis, solved exactly.

The cascade (docs/cascade.md, docs/numerics.md) hands each level that its closed form cannot
settle to :func:`solve_level_qp` as an :class:`~hqp.lsi.LsiProblem`

    min ½‖E v − f‖²   s.t.   lo ≤ M v ≤ up,      v = (z, s),

with ``z`` the step in an orthonormal basis of the directions the level can see and ``s`` the
level's inequality slacks, each divided by its row's norm so that every constraint row has
unit norm. The chain below always returns a feasible point and says how it got there:

1. the configured backend (with its regularisation and proximal refinements), then
   :func:`hqp.active_set.polish` on its answer, and hqp's active-set method warm-started from
   it (which stops at once at a true optimum) — the normal path when it is certified;
2. otherwise hqp's own active-set solver from the best feasible point so far (the reason is
   recorded as a *fallback*);
3. otherwise every other installed preferred backend, polished;
4. otherwise the best feasible point found, recorded as uncertified. ``v = (0, s₀)`` (no move)
   is always feasible, so this never raises.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import active_set
from .backends import (
    NONDETERMINISTIC_BACKENDS,
    PREFERRED_BACKENDS,
    available_backends,
    solve_dense_qp,
)
from .errors import BackendError
from .lsi import LsiProblem
from .numerics import CascadeNumerics


@dataclass
class LevelAnswer:
    """A level QP's answer: the point, whether it is certified, and how it was obtained."""

    v: np.ndarray
    certified: bool
    qp_calls: int
    fallback: str | None = None


def backend_attempt(p: LsiProblem, v0: np.ndarray, solver, backend: str, level: int):
    """One backend solve (regularised, with proximal refinements), polished; ``(v, ok, calls)``.

    Raises :class:`BackendError` when the backend fails; the caller decides what to do.
    """
    num: CascadeNumerics = solver.numerics
    P = p.E.T @ p.E
    q = -p.E.T @ p.f
    eps_rel, refinements = solver.numerics_for(backend)
    # ε relative to the Hessian's scale: an absolute 1e-12 is below the round-off of PᵀP for
    # rows of norm 1e3 and quadprog then calls P "not positive definite".
    eps = eps_rel * max(1.0, float(np.abs(np.diag(P)).max()) if P.size else 1.0)
    P_reg = P + eps * np.eye(P.shape[0])
    settings = solver.settings if backend == solver.backend else solver.settings_for(backend)
    v = np.zeros_like(v0)
    calls = 0
    for _ in range(1 + (refinements if eps > 0 else 0)):
        v = solve_dense_qp(P_reg, q - eps * v, p.M, p.lo, p.up, backend, settings, level)
        calls += 1
    v, ok = active_set.polish(p, v, num)
    return v, ok, calls


def solve_level_qp(p: LsiProblem, v0: np.ndarray, solver, level: int) -> LevelAnswer:
    """The fallback chain of the module docstring; ``v0`` must be feasible."""
    num: CascadeNumerics = solver.numerics
    best, best_value = v0, p.objective(v0)
    calls = 0
    reasons: list[str] = []

    def keep(v):
        nonlocal best, best_value
        if p.feasible(v, num.feasibility_tol) and p.objective(v) <= best_value:
            best, best_value = v, p.objective(v)

    try:
        v, ok, n_calls = backend_attempt(p, v0, solver, solver.backend, level)
        calls += n_calls
        if ok:
            return _certified(p, v, v0, solver, calls)
        if solver.backend not in NONDETERMINISTIC_BACKENDS:  # not a start: see above
            keep(v)
        reasons.append(f"{solver.backend} answer not certified optimal")
    except BackendError as exc:
        calls += 1
        reasons.append(f"{solver.backend} failed ({_short(exc)})")
    v, ok = active_set.solve(p, best, num)
    if ok:
        reason = "; ".join([*reasons, "solved by hqp active set"])
        return LevelAnswer(_canonical(p, v, num), True, calls, reason)
    keep(v)
    reasons.append("hqp active set not certified")
    for other in _other_backends(solver.backend):
        try:
            v, ok, n_calls = backend_attempt(p, best, solver, other, level)
        except BackendError:
            calls += 1
            continue
        calls += n_calls
        if ok:
            reason = "; ".join([*reasons, f"solved by {other}"])
            return LevelAnswer(_canonical(p, v, num), True, calls, reason)
        keep(v)
    reasons.append("no certified answer: best feasible point kept")
    return LevelAnswer(best, False, calls, "; ".join(reasons))


def _certified(p: LsiProblem, v, v0, solver, calls: int) -> LevelAnswer:
    """The answer from a backend's certified ``v``.

    The KKT test is normwise: blind to a row 1e-8 lighter than its neighbours. The active-set
    method, warm-started here, judges by the objective itself: it stops at once at a true
    optimum and otherwise moves to one. A backend whose answer varies between identical calls
    does not seed it: the start is then the level's own feasible point, so the answer is the
    same bits every time. Last, an answer outside a bound beyond round-off is replaced
    (:func:`_inside_to_roundoff`)."""
    num: CascadeNumerics = solver.numerics
    start = v0 if solver.backend in NONDETERMINISTIC_BACKENDS else v
    better, ok_better = active_set.solve(p, start, num)
    if start is v0 and not (ok_better and p.objective(better) <= p.objective(v)):
        better, ok_better = active_set.solve(p, v, num)
    reason = None
    if not ok_better:
        answer = _canonical(p, v, num)
    else:
        if active_set.significant_gain(p, v, better, num):
            reason = f"{solver.backend} answer not optimal; improved by hqp active set"
        answer = _canonical(p, better, num)  # (else the same optimum)
    inside = _inside_to_roundoff(p, answer, v0, num)
    if inside is not None:
        answer = inside
        reason = (
            f"{solver.backend} answer outside a bound beyond round-off; "
            "solved by hqp active set from the level's feasible point"
        )
    return LevelAnswer(answer, True, calls, reason)


def _inside_to_roundoff(p: LsiProblem, v, v0, num: CascadeNumerics):
    """hqp's active set from the level's feasible point ``v0``, certified and meeting every
    row to the round-off of its own terms, where the certified answer ``v`` does not (else
    None).

    The certificate accepts a violation of ``feasibility_tol`` (relative to ``‖ẏ‖``, the
    accuracy of an iterative backend's answer); ``lstsq_rcond`` of a row's own terms
    (``offset + |M_i|·|v|``, the ratio test's round-off) is what an exact point leaves. Where
    the rows the answer holds are nearly but not exactly consistent, the gap between the two
    buys a long move: OSQP's answer to the final stage of fuzz ``near-singular`` 1224003874
    held seven rows of a six-dimensional space, 1.45e-6 outside two of them (0.93 of the
    tolerance at ``‖ẏ‖`` = 1.6e6) and 18 away from the exact optimum (the start itself, where
    all seven are met); a level-3 row went 3.3e-6 outside, and the refinement read the far
    vertex (two held rows at their other bound): level 7 came out 6e-6 relative high. The
    active set moves by ratio tests, which stop on a bound to round-off."""
    if _meets_rows(p, v, num) or not _meets_rows(p, v0, num):
        return None
    other, ok = active_set.solve(p, v0, num)
    if not ok:
        return None
    other = _canonical(p, other, num)
    return other if _meets_rows(p, other, num) else None


def _meets_rows(p: LsiProblem, v, num: CascadeNumerics) -> bool:
    """Is every row met to the round-off of its own terms (``lstsq_rcond`` of them)?"""
    return p.feasible(v, num.lstsq_rcond)


def _canonical(p: LsiProblem, v: np.ndarray, num: CascadeNumerics) -> np.ndarray:
    """The certified optimum ``v`` solved again on the active set it reveals.

    The active-set method's last point depends on its path, hence on the last bits of the
    backend's answer (ProxQP's vary between identical calls); solved from the active set alone,
    the answer is the same bits every time (item 5 of issue #8: determinism).
    """
    exact, ok = active_set.polish(p, v, num)
    return exact if ok else v


def _other_backends(current: str) -> list[str]:
    installed = available_backends()
    return [b for b in PREFERRED_BACKENDS if b in installed and b != current]


def _short(exc: Exception) -> str:
    text = str(exc)
    return text if len(text) <= 120 else text[:117] + "..."
