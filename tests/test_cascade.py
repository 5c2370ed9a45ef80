"""hqp.CascadeQP against exact references (docs/cascade.md), on every installed backend.

Per-level optimality is checked as ``|‖w_k‖² − ref_k| ≤ 1e-6 (1 + |ref_k|)`` for every level k.
Where the reference gives the unique minimum-norm solution x, ``sol.x`` is compared to it with
``atol = 1e-5``. Justification: x is a Lipschitz function of the data, and what matters is the
sensitivity of x to a level being solved slightly off. The equality stacks keep every
structurally non-zero projected singular value above 0.05 (asserted in test_references.py), so a
level solved to ~1e-8 moves x by <= ~2e-7. For the random mixed stacks the measured sensitivity
``max |dx| / |d bound|`` is 0.2-2.5 on 15 of the 16 seeds and ~215 on seed 12 (|x| ≈ 30, nearly
parallel active rows), deliberately kept as an ill-conditioned case: there 1e-5 still allows a
level error of ~5e-8, far above what an exact active-set QP (quadprog, DAQP: ~1e-12) or a QP
run at 1e-9..1e-10 tolerances delivers. A wrong active set or nullspace moves x by O(0.1).
Slack rows are compared with the same 1e-5.
"""

from __future__ import annotations

import numpy as np
import pytest
import references as R

import hqp

INF = np.inf
LEVEL_TOL = 1e-6  # |a - b| <= LEVEL_TOL * (1 + |b|) on every ||w_k||^2
X_TOL = 1e-5  # see the module docstring

KINDS = ("projected", "dependent", "conflict", "empty-null", "all")
RANK_DEFICIENT_CASES = [(kind, seed) for kind in KINDS for seed in range(3)]  # 15 instances


# ------------------------------------------------------------------------------------------
# helpers
# ------------------------------------------------------------------------------------------


def equality_levels(stack):
    """One multi-row Equality task per level."""
    return [[hqp.Equality(J, b, name=f"eq{k + 1}")] for k, (J, b) in enumerate(stack)]


def row_task_levels(levels):
    """Reference-form levels -> hqp levels with one task per row (Equality iff lo == hi)."""
    out = []
    for k, (A, lo, hi) in enumerate(levels):
        tasks = []
        for i in range(A.shape[0]):
            name = f"L{k + 1}r{i}"
            if lo[i] == hi[i]:
                tasks.append(hqp.Equality(A[i : i + 1], lo[i : i + 1], name=name))
            else:
                tasks.append(hqp.Inequality(A[i : i + 1], lo[i : i + 1], hi[i : i + 1], name=name))
        out.append(tasks)
    return out


def assert_matches_reference(sol, ref, *, x=True, what=""):
    got = np.asarray(sol.residuals, dtype=float)
    want = np.asarray(ref.residuals, dtype=float)
    assert got.shape == want.shape, f"{what}: {got.shape} levels, expected {want.shape}"
    errors = [R.level_error(g, w) for g, w in zip(got, want, strict=True)]
    bad = [k for k, e in enumerate(errors) if e > LEVEL_TOL]
    assert not bad, (
        f"{what}: per-level optimality violated at level(s) {[k + 1 for k in bad]}: "
        f"hqp ||w||^2 = {got.tolist()}, reference = {want.tolist()}, errors = {errors}"
    )
    for k, (ws, wr) in enumerate(zip(sol.slacks, ref.slacks, strict=True)):
        np.testing.assert_allclose(
            ws, wr, atol=X_TOL, err_msg=f"{what}: slack rows of level {k + 1}"
        )
    if x:
        np.testing.assert_allclose(sol.x, ref.x, atol=X_TOL, err_msg=f"{what}: x")


def assert_solution_interface(sol, levels, backend):
    p = len(levels)
    assert isinstance(sol.x, np.ndarray) and sol.x.shape == (levels[0][0].J.shape[1],)
    assert len(sol.slacks) == p and len(sol.residuals) == p and len(sol.status) == p
    for k, level in enumerate(levels):
        assert sol.slacks[k].shape == (sum(t.J.shape[0] for t in level),)
        # slacks are recomputable from x (task-row order) and residuals are their squared norms
        y_rows = np.concatenate([t.J @ sol.x for t in level])
        lo = np.concatenate([t.lower for t in level])
        up = np.concatenate([t.upper for t in level])
        np.testing.assert_allclose(sol.slacks[k], y_rows - np.clip(y_rows, lo, up), atol=1e-12)
        assert sol.residuals[k] == pytest.approx(float(sol.slacks[k] @ sol.slacks[k]), abs=1e-14)
    assert all(isinstance(s, str) for s in sol.status)
    assert isinstance(sol.backend, str) and sol.backend == backend
    assert isinstance(sol.solve_time, float) and sol.solve_time >= 0.0


# ------------------------------------------------------------------------------------------
# backends
# ------------------------------------------------------------------------------------------


def test_available_backends_is_a_subset_of_installed_qpsolvers_backends():
    import qpsolvers

    names = hqp.available_backends()
    assert isinstance(names, list) and names
    assert set(names) <= set(qpsolvers.available_solvers)
    for name in ("osqp", "proxqp", "daqp", "quadprog"):
        if name in qpsolvers.available_solvers:
            assert name in names, f"installed backend {name!r} missing from available_backends()"


def test_cascade_reports_its_backend_and_solution_interface(backend):
    levels = [
        [hqp.Inequality(np.eye(3)[:1], upper=[0.2], name="limit")],
        [
            hqp.Equality([[1.0, 1.0, 0.0]], [1.0], name="sum"),
            hqp.Inequality([[0, 0, 1.0]], lower=[1.0]),
        ],
        [hqp.Equality(np.eye(3), [2.0, 2.0, 2.0], name="target")],
    ]
    sol = hqp.CascadeQP(backend=backend).solve(levels)
    assert_solution_interface(sol, levels, backend)


# ------------------------------------------------------------------------------------------
# (a) equality stacks vs the closed-form nullspace recursion
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("kind", "seed"), RANK_DEFICIENT_CASES, ids=lambda v: str(v))
def test_cascade_matches_nullspace_recursion_on_rank_deficient_stacks(backend, kind, seed):
    stack = R.rank_deficient_equality_stack(seed, kind)
    ref = R.nullspace_recursion(stack)
    levels = equality_levels(stack)
    sol = hqp.CascadeQP(backend=backend).solve(levels)
    assert_solution_interface(sol, levels, backend)
    assert_matches_reference(sol, ref, what=f"{kind}/{seed} on {backend}")


@pytest.mark.parametrize("seed", range(4))
def test_cascade_matches_nullspace_recursion_with_one_task_per_row(backend, seed):
    """Same stacks, each row its own task: a level's rows are its tasks' rows in order."""
    stack = R.rank_deficient_equality_stack(seed, "all")
    ref = R.nullspace_recursion(stack)
    levels = row_task_levels([R.equality_level(J, b) for J, b in stack])
    sol = hqp.CascadeQP(backend=backend).solve(levels)
    assert_matches_reference(sol, ref, what=f"all/{seed} row tasks on {backend}")


def test_cascade_solves_a_single_full_rank_level_exactly(backend):
    rng = np.random.default_rng(7)
    J = rng.standard_normal((6, 6))
    b = rng.standard_normal(6)
    sol = hqp.CascadeQP(backend=backend).solve([[hqp.Equality(J, b)]])
    np.testing.assert_allclose(sol.x, np.linalg.solve(J, b), atol=1e-9)
    assert sol.residuals[0] < 1e-16


# ------------------------------------------------------------------------------------------
# (b) hand-made inequality cases
# ------------------------------------------------------------------------------------------


def _hand_cases():
    e2 = np.eye(2)
    e3 = np.eye(3)
    return {
        # x fixed to 1 by level 2 (slack -1), y then pushed to -1 by x + y <= 0
        "box-then-conflicting-box": (
            [
                [hqp.Inequality(e2[:1], lower=[-1.0], upper=[1.0], name="x-box")],
                [hqp.Inequality(e2[:1], lower=[2.0], upper=[3.0], name="x-far")],
                [hqp.Inequality(e2[1:], lower=[-1.0], upper=[1.0], name="y-box")],
                [hqp.Inequality([[1.0, 1.0]], upper=[0.0], name="sum<=0")],
            ],
            [1.0, -1.0],
            [[0.0], [-1.0], [0.0], [0.0]],
        ),
        # the issue's example: limit x <= 0.2, then x + y = 1, then (x, y) = (2, 2)
        "issue-limit-sum-target": (
            [
                [hqp.Inequality(e2[:1], lower=None, upper=np.array([0.2]), name="limit")],
                [hqp.Equality(np.array([[1.0, 1.0]]), np.array([1.0]), name="sum")],
                [hqp.Equality(e2, np.array([2.0, 2.0]), name="target")],
            ],
            [0.2, 0.8],
            [[0.0], [0.0], [-1.8, -1.2]],
        ),
        # one-sided: x >= 1, x + y >= 3, then min ||(x, y)||: the min-norm point of x + y = 3
        "one-sided-lower-bounds": (
            [
                [hqp.Inequality([[1.0, 0.0]], lower=[1.0], name="x>=1")],
                [hqp.Inequality([[1.0, 1.0]], lower=[3.0], upper=[np.inf], name="x+y>=3")],
                [hqp.Equality(e2, [0.0, 0.0], name="rest")],
            ],
            [1.5, 1.5],
            [[0.0], [0.0], [1.5, 1.5]],
        ),
        # x <= -1 above x >= 1: level 2 keeps slack -2 at x = -1
        "conflicting-inequalities-at-two-levels": (
            [
                [hqp.Inequality([[1.0, 0.0]], upper=[-1.0], name="x<=-1")],
                [hqp.Inequality([[1.0, 0.0]], lower=[1.0], name="x>=1")],
                [hqp.Equality([[0.0, 1.0]], [2.0], name="y=2")],
            ],
            [-1.0, 2.0],
            [[0.0], [-2.0], [0.0]],
        ),
        # x + y = 2, then 0.5 <= x - y <= 1 feasible; the min-norm point sits on x - y = 0.5
        "inequality-below-equality": (
            [
                [hqp.Equality([[1.0, 1.0]], [2.0], name="sum")],
                [hqp.Inequality([[1.0, -1.0]], lower=[0.5], upper=[1.0], name="diff")],
            ],
            [1.25, 0.75],
            [[0.0], [0.0]],
        ),
        # a mixed level (equality task then inequality task): x + y = 2 and y >= 0 allow
        # x <= 2 only, so x >= 3 below keeps slack -1
        "mixed-level-then-unreachable-bound": (
            [
                [
                    hqp.Equality([[1.0, 1.0]], [2.0], name="sum"),
                    hqp.Inequality([[0.0, 1.0]], lower=[0.0], name="y>=0"),
                ],
                [hqp.Inequality([[1.0, 0.0]], lower=[3.0], name="x>=3")],
            ],
            [2.0, 0.0],
            [[0.0, 0.0], [-1.0]],
        ),
        # contradictory pair in one level: x <= 0 and x >= 2 meet half-way (slacks 1, -1)
        "contradictory-pair-within-a-level": (
            [
                [
                    hqp.Inequality([[1.0, 0.0]], upper=[0.0], name="x<=0"),
                    hqp.Inequality([[1.0, 0.0]], lower=[2.0], name="x>=2"),
                ],
                [hqp.Equality([[-1.0, 1.0]], [0.0], name="y=x")],
            ],
            [1.0, 1.0],
            [[1.0, -1.0], [0.0]],
        ),
        # inequality on z caps an equality on (x, y, z)
        "bound-caps-one-coordinate-of-an-equality": (
            [
                [hqp.Inequality(e3[2:], lower=[0.0], upper=[0.5], name="z-box")],
                [hqp.Equality(e3, [1.0, 2.0, 3.0], name="xyz")],
            ],
            [1.0, 2.0, 0.5],
            [[0.0], [0.0, 0.0, -2.5]],
        ),
    }


HAND_CASE_NAMES = sorted(_hand_cases())


@pytest.mark.parametrize("name", HAND_CASE_NAMES)
def test_cascade_reproduces_hand_computed_inequality_cases(backend, name):
    levels, x, slacks = _hand_cases()[name]
    sol = hqp.CascadeQP(backend=backend).solve(levels)
    assert_solution_interface(sol, levels, backend)
    np.testing.assert_allclose(sol.x, x, atol=X_TOL, err_msg=f"{name} on {backend}: x")
    for k, want in enumerate(slacks):
        np.testing.assert_allclose(
            sol.slacks[k], want, atol=X_TOL, err_msg=f"{name} on {backend}: slacks of level {k + 1}"
        )
        want_r = float(np.sum(np.square(want)))
        assert R.level_error(sol.residuals[k], want_r) <= LEVEL_TOL, (name, k + 1, sol.residuals)


def test_issue_example_exactly_as_reported(backend):
    J1 = np.eye(2)[:1]
    J2 = np.array([[1.0, 1.0]])
    J3 = np.eye(2)
    levels = [
        [hqp.Inequality(J1, lower=None, upper=np.array([0.2]), name="limit")],
        [hqp.Equality(J2, np.array([1.0]), name="sum")],
        [hqp.Equality(J3, np.array([2.0, 2.0]), name="target")],
    ]
    sol = hqp.CascadeQP(backend=backend).solve(levels)
    np.testing.assert_allclose(sol.x, [0.2, 0.8], atol=1e-6)
    np.testing.assert_allclose(sol.slacks[2], [-1.8, -1.2], atol=1e-6)
    assert sol.residuals[2] == pytest.approx(4.68, rel=1e-6)


# ------------------------------------------------------------------------------------------
# (c) random mixed stacks vs the exact enumeration oracle
# ------------------------------------------------------------------------------------------

MIXED_SEEDS = range(16)


@pytest.mark.parametrize("seed", MIXED_SEEDS)
def test_cascade_matches_exact_enumeration_on_random_mixed_stacks(backend, seed):
    ref_levels = R.random_mixed_stack(seed)
    ref = R.lexicographic_enumeration(ref_levels)
    levels = row_task_levels(ref_levels)
    sol = hqp.CascadeQP(backend=backend).solve(levels)
    assert_solution_interface(sol, levels, backend)
    assert_matches_reference(sol, ref, what=f"mixed/{seed} on {backend}")


@pytest.mark.parametrize("seed", range(4))
def test_cascade_mixed_stacks_with_grouped_tasks(backend, seed):
    """The same stacks, each level one Inequality task holding all its rows (equality rows as
    two-sided rows with lower == upper, which an Inequality represents exactly)."""
    ref_levels = R.random_mixed_stack(seed)
    ref = R.lexicographic_enumeration(ref_levels)
    levels = [
        [hqp.Inequality(A, lo, hi, name=f"level{k + 1}")]
        for k, (A, lo, hi) in enumerate(ref_levels)
    ]
    sol = hqp.CascadeQP(backend=backend).solve(levels)
    assert_matches_reference(sol, ref, what=f"mixed-grouped/{seed} on {backend}")


# ------------------------------------------------------------------------------------------
# (e) DAQP's hierarchical mode is not an oracle
# ------------------------------------------------------------------------------------------


def _first_daqp_failure():
    """The first (kind, seed) of a fixed list where DAQP's hierarchical LS is lexicographically
    worse than the exact reference by more than LEVEL_TOL."""
    for kind in ("projected", "dependent", "all"):
        for seed in range(10):
            stack = R.rank_deficient_equality_stack(seed, kind)
            levels = [R.equality_level(J, b) for J, b in stack]
            ref = R.nullspace_recursion(stack)
            x, _ = R.daqp_hierarchical(levels)
            got = R.level_residuals(levels, x)
            for k, (g, r) in enumerate(zip(got, ref.residuals, strict=True)):
                if R.level_error(g, r) > LEVEL_TOL:
                    if g > r:  # the first differing level decides the lexicographic order
                        return kind, seed, k, got, ref
                    break
    return None


def test_daqp_hierarchical_is_worse_than_exact_where_the_cascade_is_right(backend):
    pytest.importorskip("daqp")
    found = _first_daqp_failure()
    assert found is not None, "DAQP's hierarchical mode matched the exact reference everywhere"
    kind, seed, k, daqp_res, ref = found
    # DAQP: strictly (and lexicographically) worse at level k + 1
    assert daqp_res[k] > ref.residuals[k] + LEVEL_TOL * (1 + ref.residuals[k])
    higher = zip(daqp_res[:k], ref.residuals[:k], strict=True)
    assert all(R.level_error(g, r) <= LEVEL_TOL for g, r in higher)
    # hqp's cascade on the same stack: per-level optimal
    sol = hqp.CascadeQP(backend=backend).solve(
        equality_levels(R.rank_deficient_equality_stack(seed, kind))
    )
    assert_matches_reference(
        sol, ref, what=f"{kind}/{seed} (DAQP fails level {k + 1}) on {backend}"
    )


@pytest.mark.parametrize("seed", range(10))
def test_daqp_hierarchical_agrees_with_cascade_on_full_rank_unit_row_stacks(backend, seed):
    """Cross-check only: with unit-norm rows and a full-row-rank stack DAQP's hierarchical mode
    is accurate to ~1e-6 (its soft-constraint regularisation), so agreement to 1e-4."""
    pytest.importorskip("daqp")
    stack = R.random_full_rank_unit_stack(seed, n=6, rows=(2, 2, 4))
    levels = [R.equality_level(J, b) for J, b in stack]
    x_daqp, flag = R.daqp_hierarchical(levels)
    assert flag > 0, f"daqp exitflag {flag}"
    sol = hqp.CascadeQP(backend=backend).solve(equality_levels(stack))
    daqp_res = R.level_residuals(levels, x_daqp)
    for k, (a, b) in enumerate(zip(sol.residuals, daqp_res, strict=True)):
        assert abs(a - b) <= 1e-4 * (1 + abs(b)), (k + 1, sol.residuals, daqp_res)
    np.testing.assert_allclose(sol.x, x_daqp, atol=1e-4)


def test_damping_bounds_the_rate_near_a_singular_level(backend):
    """μ-damping caps ‖ẏ‖ at 1/(2√μ) times the task rate; μ = 0 is the exact (huge) answer."""
    J = np.array([[1.0, 0.0], [1.0, 1e-4]])  # nearly singular: σ_min ≈ 7e-5
    target = np.array([0.1, 0.1 + 1e-3])
    levels = [[hqp.Equality(J, target)]]
    exact = hqp.CascadeQP(backend=backend).solve(levels).x
    np.testing.assert_allclose(exact, [0.1, 10.0], rtol=1e-6)
    mu = 1e-3
    damped = hqp.CascadeQP(backend=backend, damping=mu).solve(levels).x
    assert np.linalg.norm(damped) <= np.linalg.norm(target) / (2 * np.sqrt(mu))
    # the damping also holds when an active bound makes the level singular (QP path)
    bounded = [[hqp.Inequality(np.array([[0.0, 1.0]]), lower=[-0.5], upper=[0.5])]] + levels
    sol = hqp.CascadeQP(backend=backend, damping=mu).solve(bounded)
    assert abs(sol.x[1]) <= 0.5 + 1e-9


def test_damping_must_be_a_nonnegative_number():
    with pytest.raises(hqp.ConfigurationError, match="damping"):
        hqp.CascadeQP(damping=-1.0)


# ------------------------------------------------------------------------------------------
# numerics settings and the root causes of issue #8, each as its 2-variable reproduction
# ------------------------------------------------------------------------------------------


def test_readme_numerics_table_matches_cascade_numerics():
    import dataclasses
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    rows = dict(re.findall(r"^\| `(\w+)` \| ([^|]+?) \|", text, flags=re.M))
    defaults = hqp.CascadeNumerics()
    for field in dataclasses.fields(defaults):
        assert field.name in rows, f"README numerics table lacks {field.name}"
        assert eval(rows[field.name]) == getattr(defaults, field.name), field.name  # noqa: S307


def test_numerics_are_passed_per_solver():
    loose = hqp.CascadeNumerics(rank_tol=1e-3)
    levels = [[hqp.Equality([[1.0, 0.0], [1.0, 1e-5]], [1.0, 2.0])]]
    strict_sol = hqp.CascadeQP("quadprog").solve(levels)
    loose_sol = hqp.CascadeQP("quadprog", numerics=loose).solve(levels)
    assert strict_sol.residuals[0] < 1e-20 and strict_sol.dropped == {}
    assert loose_sol.dropped == {0: 1} and loose_sol.residuals[0] > 0.1  # said, not hidden


def test_a_tiny_row_with_a_unit_bound_is_met_exactly(backend):
    sol = hqp.CascadeQP(backend).solve([[hqp.Inequality([[1e-6, 0.0]], lower=[1.0])]])
    np.testing.assert_allclose(sol.x, [1e6, 0.0], rtol=1e-12, atol=1e-12)
    assert sol.residuals[0] <= 1e-20  # round-off of x = 1e6


def test_rows_of_norm_1e200_do_not_overflow(backend):
    sol = hqp.CascadeQP(backend).solve([[hqp.Equality(np.full((1, 2), 1e200), [1.0])]])
    np.testing.assert_allclose(sol.x, [5e-201, 5e-201], rtol=1e-12)


def test_a_large_lower_bound_is_met_exactly_not_to_a_relative_tolerance(backend):
    levels = [
        [hqp.Inequality([[1.0, 0.0]], lower=[1e7], name="big")],
        [hqp.Equality(np.eye(2), [0.0, 0.0], name="rest")],
    ]
    sol = hqp.CascadeQP(backend).solve(levels)
    assert sol.residuals[0] <= 1e-10 and abs(sol.x[0] - 1e7) <= 1e-5


def test_a_level_with_no_freedom_left_builds_no_qp(backend):
    levels = [
        [hqp.Equality(np.eye(2), [1.0, 2.0])],
        [hqp.Inequality([[1.0, 1.0]], lower=[3.0 + 1e-15], upper=[4.0])],
    ]
    sol = hqp.CascadeQP(backend).solve(levels)
    assert sol.status[1] == "locked" and sol.qp_calls == 0
    np.testing.assert_allclose(sol.x, [1.0, 2.0])


def test_solution_reports_active_sets_and_level_times(backend):
    levels = [
        [hqp.Inequality(np.eye(2), lower=[-np.inf, 0.5], upper=[0.2, np.inf], name="box")],
        [hqp.Equality([[1.0, 1.0]], [0.0], name="sum")],
    ]
    sol = hqp.CascadeQP(backend).solve(levels)
    assert len(sol.level_times) == 2 and all(t >= 0 for t in sol.level_times)
    assert sol.active_sets[0].tolist() == [1] and sol.active_sets[1].size == 0


def test_the_data_size_past_the_range_of_doubles_is_inf_not_an_exception():
    """A runaway mission (q10-large on ``cascade-exact``) took the numpy path's size of the
    data past 1e308, where a Python float's ``** 2`` raised OverflowError."""
    from types import SimpleNamespace

    from hqp.active_set import _squared_size

    p = SimpleNamespace(E=np.array([[1e200]]), f=np.array([1.0]), offset=0.0)
    with np.errstate(over="ignore"):
        assert _squared_size(p, np.array([1e200])) == np.inf
    p = SimpleNamespace(E=np.array([[3.0]]), f=np.array([4.0]), offset=1.0)
    assert _squared_size(p, np.array([0.0])) == 49.0  # (3 · (0 + 1) + 4)²
