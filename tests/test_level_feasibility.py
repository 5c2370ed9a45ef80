"""A level's answer meets its rows to round-off wherever an exactly feasible optimum is there.

The certificate accepts a violation of ``feasibility_tol · ‖ẏ‖`` (the accuracy of an iterative
backend); on near-singular stacks that gap buys long moves along directions the rows barely
see, and the refinement then reads the structure of a far vertex (docs/numerics.md §6, "Fuzz
seeds 1224/1225/2026 on osqp"). A certified answer outside a bound beyond the round-off of
the row's own terms is replaced by hqp's active set from the level's feasible point
(``hqp.level_qp._inside_to_roundoff``).
"""

from __future__ import annotations

import warnings

import fuzz_cases as F
import numpy as np
import pytest

import hqp
import hqp.cascade_run
import hqp.level_qp
from hqp.numerics import DEFAULT_NUMERICS

lexmp = pytest.importorskip("lexmp")
pytestmark = pytest.mark.skipif(
    "osqp" not in hqp.available_backends(), reason="the cases are OSQP's answers"
)
CASES = [("near-singular", 1224003874, 7), ("near-singular", 2026006522, 6),
         ("near-singular", 2026006633, 5)]  # fmt: skip


def _answers(name, seed, monkeypatch):
    """osqp's solution, and every level QP's ``(problem, feasible start, answer)``."""
    seen = []
    solve = hqp.cascade_run.solve_level_qp

    def spy(p, v0, solver, level):
        answer = solve(p, v0, solver, level)
        seen.append((p, v0, answer))
        return answer

    monkeypatch.setattr(hqp.cascade_run, "solve_level_qp", spy)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = hqp.CascadeQP("osqp").solve(F.to_hqp(F.case(name, seed)))
    return sol, seen


@pytest.mark.parametrize("name, seed, level", CASES)
def test_every_level_answer_meets_its_rows_to_round_off(name, seed, level, monkeypatch):
    """Each QP answer of the cascade is inside every bound up to ``lstsq_rcond`` of the row's own
    terms where its feasible start is; the 50-digit optimum is met on every level. With the rule
    before (the certificate's ``feasibility_tol`` only) some answer is outside beyond that and
    ``level`` is missed (wrong against the certified 50-digit optimum)."""
    levels = F.case(name, seed)
    bounds = F.to_bounds(levels, F.n_vars(levels))
    exact = lexmp.solve(bounds)
    assert exact.certified
    num = DEFAULT_NUMERICS
    sol, seen = _answers(name, seed, monkeypatch)
    for p, v0, answer in seen:
        if p.feasible(v0, num.lstsq_rcond):
            assert p.feasible(answer.v, num.lstsq_rcond)
    got = lexmp.exact_residuals(bounds, sol.x)
    assert F.first_wrong_level(got, exact.residuals) is None
    # the rule before
    monkeypatch.setattr(hqp.level_qp, "_inside_to_roundoff", lambda *args: None)
    sol, seen = _answers(name, seed, monkeypatch)
    assert any(
        p.feasible(v0, num.lstsq_rcond) and not p.feasible(a.v, num.lstsq_rcond)
        for p, v0, a in seen
    )
    got = lexmp.exact_residuals(bounds, sol.x)
    assert F.first_wrong_level(got, exact.residuals) == level


def test_the_replacement_is_recorded_as_a_fallback(monkeypatch):
    """Where the rule replaced an answer, ``Solution.fallbacks`` says so (the final stage of
    1224003874: index ``len(levels)``)."""
    sol, _ = _answers("near-singular", 1224003874, monkeypatch)
    assert "beyond round-off" in sol.fallbacks[8]
    assert np.all(np.isfinite(sol.x))
