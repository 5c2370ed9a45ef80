"""The compiled cascade kernel (``CascadeQP(kernel="numba")``, docs/performance.md).

Exactness first: on every test stack the fast path's per-level optimum ``‖w_k‖²`` must match the
independent references (tests/references.py) within ``KERNEL_TOL · (1 + |ref|)`` — the kernel
solves each level exactly on a certified active set, so it is held to 1e-9, tighter than the
backends' LEVEL_TOL. A warm-started solve must give the cold solve's optimum, and valid input
must never raise on the fast path (it falls back to the reference).
"""

from __future__ import annotations

import numpy as np
import pytest
import references as R
import references_damped
from hqp.bench.stack_speed import uvms_like_stack
from test_cascade import equality_levels, row_task_levels

import hqp

KERNEL_TOL = 1e-9  # |a − b| ≤ KERNEL_TOL (1 + |b|) on every ‖w_k‖²
DATA = "tests/data/uvms_stacks.npz"


def fast(**kw) -> hqp.CascadeQP:
    return hqp.CascadeQP("quadprog", kernel="numba", **kw)


def level_errors(got, want) -> list[float]:
    return [abs(g - w) / (1.0 + abs(w)) for g, w in zip(got, want, strict=True)]


def assert_levels(got, want, what):
    err = level_errors(got, want)
    assert max(err) <= KERNEL_TOL, f"{what}: ‖w_k‖² {got}, expected {want} (errors {err})"


def mission_stacks():
    data = np.load(DATA, allow_pickle=True)
    names = sorted({k.split("/")[0] for k in data.files if k != "meta"})
    out = {}
    for name in names:
        levels, k = [], 0
        while f"{name}/{k}/0/J" in data.files:
            tasks, t = [], 0
            while f"{name}/{k}/{t}/J" in data.files:
                J, lo, up = (data[f"{name}/{k}/{t}/{f}"] for f in ("J", "lower", "upper"))
                eq = np.array_equal(lo, up)
                tasks.append(hqp.Equality(J, lo) if eq else hqp.Inequality(J, lo, up))
                t += 1
            levels.append(tasks)
            k += 1
        out[name] = levels
    return out


@pytest.mark.parametrize("seed", range(40))
def test_kernel_matches_exact_enumeration_on_random_mixed_stacks(seed):
    ref_levels = R.random_mixed_stack(seed)
    sol = fast().solve(row_task_levels(ref_levels))
    assert sol.extras["kernel"] == "numba"
    got = R.level_residuals(ref_levels, sol.x)
    assert_levels(got, R.lexicographic_enumeration(ref_levels).residuals, f"mixed/{seed}")


@pytest.mark.parametrize("kind", ("projected", "dependent", "conflict", "empty-null", "all"))
@pytest.mark.parametrize("seed", range(3))
def test_kernel_matches_nullspace_recursion_on_rank_deficient_stacks(kind, seed):
    stack = R.rank_deficient_equality_stack(seed, kind)
    ref = R.nullspace_recursion(stack)
    sol = fast().solve(equality_levels(stack))
    assert_levels(sol.residuals, ref.residuals, f"{kind}/{seed}")
    np.testing.assert_allclose(sol.x, ref.x, atol=1e-9)


def test_kernel_is_kkt_certified_and_matches_the_reference_on_mission_stacks():
    """The stored UVMS mission stacks (singular wrist, degenerate vertex, singular arm)."""
    for name, levels in mission_stacks().items():
        sol = fast().solve(levels)
        ref = hqp.CascadeQP("quadprog").solve(levels)
        rl = [R.as_bounds(level) for level in levels]
        kkt = max(R.kkt_certificate(rl, sol.x, k) for k in range(len(rl)))
        assert kkt <= KERNEL_TOL, f"{name}: KKT residual {kkt}"
        # the reference itself is exact only to its backend's ~1e-9 (quadprog's ε bias)
        assert max(level_errors(sol.residuals, ref.residuals)) <= 1e-8, name


def test_kernel_reaches_the_known_lexls_answer():
    path = "tests/data/lexls/test_01.dat"
    problem = R.parse_lexls(path)
    sol = fast().solve(hqp.read_lexls(path))
    want = R.level_residuals(problem.as_bounds(), problem.solution)
    assert sol.extras["kernel"] == "numba"
    assert abs(sol.residuals[4] - want[4]) <= KERNEL_TOL * want[4]
    assert max(sol.residuals[:4]) <= 1e-18


@pytest.mark.parametrize("damping", (0.0, 1e-3))
def test_warm_start_gives_the_cold_optimum_along_a_drifting_stack(damping):
    """A control loop: the same structure, data drifting step to step; warm == cold."""
    solver, cold = fast(damping=damping), fast(damping=damping, warm_start=False)
    base = uvms_like_stack(3)
    rng = np.random.default_rng(0)
    warm_steps = 0
    for step in range(30):
        levels = [[_drift(t, 0.02 * step, rng) for t in level] for level in base]
        a, b = solver.solve(levels), cold.solve(levels)
        warm_steps += a.extras.get("warm", False)
        assert b.extras.get("warm") is False
        assert max(level_errors(a.residuals, b.residuals)) <= KERNEL_TOL, step
        np.testing.assert_allclose(a.x, b.x, atol=1e-8 * (1 + np.abs(b.x).max()))
    assert warm_steps == 29  # every step after the first reused the kept active sets


def _drift(task, s, rng):
    J = task.J + s * np.sin(np.arange(task.J.size).reshape(task.J.shape))
    if isinstance(task, hqp.Equality):
        return hqp.Equality(J, task.target + s)
    return hqp.Inequality(J, task.lower, task.upper)


#: Agreement with the independent damped reference (tests/references_damped.py): its locked
#: inequalities are widened by up to 1e-9 (quadprog at degenerate vertices), which moves its
#: level optima by ~1e-9 relative (measured ≤ 6e-9 on these stacks).
DAMPED_REFERENCE_TOL = 1e-7


@pytest.mark.parametrize("seed", range(10))
def test_kernel_and_reference_cascade_meet_the_independent_damped_definition(seed):
    """Damping (docs/cascade.md): a level with equality rows minimises ‖w‖² + μ‖Δẏ‖², a level
    without stops at the point of its optimal face closest to where it started. The kernel,
    the numpy reference and an independent quadprog cascade of that definition must agree
    (the numpy path once stopped anywhere on an undamped face: 2.6e-3 off)."""
    levels = uvms_like_stack(seed)
    a = fast(damping=1e-3).solve(levels)
    b = hqp.CascadeQP("quadprog", damping=1e-3).solve(levels)
    assert a.extras["kernel"] == "numba"
    assert max(level_errors(a.residuals, b.residuals)) <= KERNEL_TOL, seed
    x = references_damped.damped_cascade([R.as_bounds(level) for level in levels], 1e-3)
    want = R.level_residuals([R.as_bounds(level) for level in levels], x)
    assert max(level_errors(a.residuals, want)) <= DAMPED_REFERENCE_TOL, seed
    assert max(level_errors(b.residuals, want)) <= DAMPED_REFERENCE_TOL, seed


def test_an_uncertified_level_falls_back_to_the_reference(monkeypatch):
    """With no active-set iteration allowed the kernel must hand the solve to the reference."""
    import hqp.warm

    monkeypatch.setattr(hqp.warm, "MAX_ACTIVE_SET_ITERATIONS", 0)
    levels = uvms_like_stack(1)
    sol = fast().solve(levels)
    ref = hqp.CascadeQP("quadprog").solve(levels)
    assert sol.extras["kernel"] == "fallback"
    assert sol.qp_calls > 0
    # the Solution says which level the kernel could not certify, and why (issue 8, item 1)
    level = sol.status.index("qp") if "qp" in sol.status else None
    assert sol.fallbacks, sol.fallbacks
    first = min(sol.fallbacks)
    assert "numba kernel" in sol.fallbacks[first] and "not certified" in sol.fallbacks[first]
    assert level is None or first <= level
    np.testing.assert_allclose(sol.x, ref.x)


def test_fast_path_keeps_the_public_errors_and_the_solution_interface():
    with pytest.raises(hqp.ConfigurationError):
        fast().solve([])
    with pytest.raises(hqp.ConfigurationError):
        hqp.CascadeQP("quadprog", kernel="fortran")
    levels = [[hqp.Inequality(np.eye(2)[:1], upper=[0.2])], [hqp.Equality([[1.0, 1.0]], [1.0])]]
    sol = fast().solve(levels)
    np.testing.assert_allclose(sol.x, [0.2, 0.8], atol=1e-12)
    assert sol.status == ["closed-form", "active-set"] or sol.status[0] == "closed-form"
    assert len(sol.slacks) == 2 and sol.backend == "quadprog"


def _nearly_dependent_stack():
    """Level 2's second row is level 1's row plus 1e-11 of another direction: a singular value
    of 1e-11 after projection, below RANK_TOL (1e-9), above round-off (1e-13)."""
    a, b = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    return [
        [hqp.Equality(a[None], [1.0])],
        [hqp.Equality(np.vstack([np.array([0.0, 0.0, 1.0]), a + 1e-11 * b]), [0.5, 2.0])],
        [hqp.Inequality(b[None], lower=[0.3])],
    ]


def test_the_fast_path_reports_levels_that_dropped_directions_as_the_reference_does():
    """Issue 8 item 7 on the kernel path: the direction is dropped (not pursued to ẏ ~ 1e11)
    and Solution.dropped says which level; a variant without the tiny component drops nothing."""
    levels = _nearly_dependent_stack()
    a, b = fast().solve(levels), hqp.CascadeQP("quadprog").solve(levels)
    assert a.extras["kernel"] == "numba"
    assert a.dropped == b.dropped == {1: 1}
    assert np.abs(a.x).max() < 10
    exact = [levels[0], [hqp.Equality([[0.0, 0.0, 1.0]], [0.5])], levels[2]]
    assert fast().solve(exact).dropped == {} == hqp.CascadeQP("quadprog").solve(exact).dropped


def test_the_fast_path_is_deterministic_and_leaves_its_inputs_untouched():
    """Issue 8 item 5 on the kernel path: cold solves of the same input are bit-identical, so are
    warm ones (each reuses the same kept working set); a warm solve reaches the cold optimum by
    another path, equal to round-off only (docs/numerics.md §5). Inputs are never modified."""
    levels = uvms_like_stack(4)
    before = [(t.J.copy(), t.lower.copy(), t.upper.copy()) for level in levels for t in level]
    cold = [fast(damping=1e-3, warm_start=False).solve(levels).x for _ in range(2)]
    solver = fast(damping=1e-3)
    warm = [solver.solve(levels).x for _ in range(3)][1:]  # the first solve of a solver is cold
    assert np.array_equal(cold[0], cold[1])
    assert np.array_equal(warm[0], warm[1])
    np.testing.assert_allclose(warm[0], cold[0], rtol=0, atol=1e-12 * np.abs(cold[0]).max())
    after = [(t.J, t.lower, t.upper) for level in levels for t in level]
    assert all(
        all(np.array_equal(u, v) for u, v in zip(p, q, strict=True))
        for p, q in zip(before, after, strict=True)
    )
