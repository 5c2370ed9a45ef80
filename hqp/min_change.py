"""Minimum change on a level's optimal face (docs/numerics.md, §2 step 6).

A level whose optimum is not unique is moved to the point of its optimal face closest to where
the level started; this module poses and solves that problem for :mod:`hqp.cascade_run`.
"""

from __future__ import annotations

import numpy as np

from . import active_set
from .lsi import LsiProblem, row_norms
from .numerics import CascadeNumerics


def minimum_change(
    problem: LsiProblem, inv_sigma: np.ndarray, v_opt: np.ndarray, num: CascadeNumerics
) -> tuple[np.ndarray, str | None]:
    """The point of the level's optimal face closest to its start (min ‖Δẏ‖), in ``v``.

    A level whose optimum is not unique (inequalities met, or rows that leave directions
    free) may end anywhere on its optimal face; the backend and the active set end at a
    *basic* point of the scaled coordinates ``u``, which moves ``ẏ`` by ``1/σ`` along
    directions a near-singular row barely sees. Those excursions (‖ẏ‖ 1e8 … 1e14) make every
    relative tolerance of the lower levels too coarse. The optimal face is the feasible set
    with ``E v`` fixed at its optimal value (the objective ½‖E v − f‖² is strictly convex in
    ``E v``); on it ``min ‖Δẏ‖² = ‖Σ⁻¹u‖²`` (``Δẏ = Zr V Σ⁻¹ u``, ``Zr V`` orthonormal) is
    again an LSI problem, solved by hqp's active set from the optimum itself (feasible by
    construction). ``problem`` is the level's problem posed at its start, ``v_opt`` its
    optimum there.
    """
    r = inv_sigma.size
    if r == 0:
        return v_opt, None
    norms = row_norms(problem.E)
    keep = norms > 0
    E_unit = problem.E[keep] / norms[keep, None]
    objective = np.hstack([np.diag(inv_sigma), np.zeros((r, v_opt.size - r))])
    # Posed around the optimum (variable Δv = v − v_opt): the face's rows ``E Δv = 0`` are then
    # exact. Written as ``E v = E v_opt``, they carried the rounding of ``E v_opt`` (eps · ‖v‖,
    # ‖v‖ the whole level step), and a row weighted 1.6e6 was left violated by 2e-5
    # (fuzz ``scaled`` 77000443).
    y = problem.M @ v_opt
    face = LsiProblem(
        objective,
        -(objective @ v_opt),
        np.vstack([problem.M, E_unit]),
        np.concatenate([np.minimum(problem.lo - y, 0.0), np.zeros(E_unit.shape[0])]),
        np.concatenate([np.maximum(problem.up - y, 0.0), np.zeros(E_unit.shape[0])]),
        problem.offset + float(np.linalg.norm(v_opt)),
    )
    start = np.zeros_like(v_opt)
    v, ok = active_set.solve(face, start, num)
    # The active set's last point depends on its path (v + α·step), hence on the last bits of
    # the backend's answer; solved again on the active set it found, it does not. That
    # exact solve also certifies points whose working set was right but whose multipliers
    # the active set could not resolve (pairs of 4e10 cancelling on a near-singular face).
    exact, exact_ok = active_set.polish(face, v, num)
    if exact_ok:
        return v_opt + exact, None
    if ok:
        return v_opt + v, None
    # Not certified (a stationarity residual 1.7× its tolerance on a face weighted 1e7):
    # every feasible point of the face is a level optimum, so the closest one found is
    # kept rather than the far-out basic point (‖ẏ‖ 6e8 instead of 2e6, whose round-off
    # then broke the higher levels' locks).
    tol = num.feasibility_tol
    best = min((c for c in (exact, v) if face.feasible(c, tol)), key=face.objective, default=start)
    if face.objective(best) < face.objective(start):
        return v_opt + best, "minimum-change step not certified: the closest optimum found kept"
    return v_opt, "minimum-change step not certified: the level optimum kept"
