"""Every error hqp raises is an :class:`hqp.HqpError` subclass with a message that names the task,
the level or the backend concerned."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

import hqp

SOLVERS = [hqp.CascadeQP, hqp.ICAT]


def _solver(cls):
    return cls(backend="quadprog") if cls is hqp.CascadeQP else cls()


def test_error_classes_form_one_family():
    for cls in (
        hqp.ShapeError,
        hqp.NonFiniteError,
        hqp.BoundsError,
        hqp.UnknownBackendError,
        hqp.BackendError,
        hqp.ConfigurationError,
    ):
        assert issubclass(cls, hqp.HqpError)


# ------------------------------------------------------------------------------------------
# task construction
# ------------------------------------------------------------------------------------------


def test_jacobian_with_nan_names_the_task():
    J = np.array([[1.0, np.nan]])
    with pytest.raises(hqp.NonFiniteError, match="arm-reach") as exc:
        hqp.Equality(J, [0.0], name="arm-reach")
    assert "J" in str(exc.value)
    with pytest.raises(hqp.NonFiniteError, match="limits"):
        hqp.Inequality(J, lower=[0.0], name="limits")


def test_target_with_inf_names_the_task():
    with pytest.raises(hqp.NonFiniteError, match="tool") as exc:
        hqp.Equality(np.eye(2), [1.0, np.inf], name="tool")
    assert "target" in str(exc.value)


def test_wrong_target_length_names_the_task_and_sizes():
    with pytest.raises(hqp.ShapeError, match="vehicle") as exc:
        hqp.Equality(np.eye(3), [1.0, 2.0], name="vehicle")
    msg = str(exc.value)
    assert "target" in msg and "3" in msg and "2" in msg


def test_wrong_bound_length_names_the_task():
    with pytest.raises(hqp.ShapeError, match="joint-limits"):
        hqp.Inequality(np.eye(3), lower=[0.0, 0.0], name="joint-limits")


def test_lower_above_upper_names_the_task_and_row():
    with pytest.raises(hqp.BoundsError, match="altitude") as exc:
        hqp.Inequality(np.eye(2), lower=[0.0, 2.0], upper=[1.0, 1.0], name="altitude")
    assert "1" in str(exc.value)  # the offending row index


def test_nan_bound_is_rejected():
    with pytest.raises(hqp.NonFiniteError, match="attitude"):
        hqp.Inequality(np.eye(1), lower=[np.nan], name="attitude")


@pytest.mark.parametrize("bad", [[-0.1], [1.5], [np.nan]])
def test_activation_outside_unit_interval_names_the_task(bad):
    with pytest.raises((hqp.BoundsError, hqp.NonFiniteError), match="manip"):
        hqp.Equality(np.eye(1), [0.0], name="manip", activation=bad)


# ------------------------------------------------------------------------------------------
# hierarchy structure
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("cls", SOLVERS, ids=lambda c: c.__name__)
def test_tasks_with_different_column_counts_raise_shape_error(cls):
    levels = [
        [hqp.Equality(np.eye(3), np.zeros(3), name="three")],
        [hqp.Equality(np.eye(2), np.zeros(2), name="two")],
    ]
    with pytest.raises(hqp.ShapeError) as exc:
        _solver(cls).solve(levels)
    msg = str(exc.value)
    assert "two" in msg or "three" in msg
    assert "2" in msg and "3" in msg


@pytest.mark.parametrize("cls", SOLVERS, ids=lambda c: c.__name__)
def test_different_column_counts_within_one_level_raise_shape_error(cls):
    levels = [
        [
            hqp.Equality(np.eye(3), np.zeros(3), name="a"),
            hqp.Equality(np.eye(4), np.zeros(4), name="b"),
        ]
    ]
    with pytest.raises(hqp.ShapeError, match="'b'|'a'"):
        _solver(cls).solve(levels)


@pytest.mark.parametrize("cls", SOLVERS, ids=lambda c: c.__name__)
def test_empty_level_list_is_a_configuration_error(cls):
    with pytest.raises(hqp.ConfigurationError):
        _solver(cls).solve([])


def test_empty_level_is_valid_for_the_cascade_and_trivially_met():
    levels = [[hqp.Equality(np.eye(2), [1.0, 2.0])], [], [hqp.Equality(np.eye(2), [0.0, 0.0])]]
    sol = hqp.CascadeQP().solve(levels)
    assert sol.status[1] == "empty" and sol.residuals[1] == 0.0 and sol.slacks[1].shape == (0,)
    np.testing.assert_allclose(sol.x, [1.0, 2.0], atol=1e-12)


def test_hierarchy_of_empty_levels_only_is_a_configuration_error():
    with pytest.raises(hqp.ConfigurationError, match="empty"):
        hqp.CascadeQP().solve([[], []])


def test_icat_level_with_different_icat_parameters_is_a_configuration_error():
    levels = [
        [
            hqp.Equality(np.eye(2)[:1], [0.0], name="fast", icat=(1e-4, 1e-2, 10.0)),
            hqp.Equality(np.eye(2)[1:], [0.0], name="manipulability", icat=(1e-6, 1e-4, 10.0)),
        ]
    ]
    with pytest.raises(hqp.ConfigurationError, match="level 1") as exc:
        hqp.ICAT().solve(levels)
    msg = str(exc.value)
    assert "fast" in msg and "manipulability" in msg


def test_icat_tasks_with_different_parameters_on_different_levels_are_fine():
    levels = [
        [hqp.Equality(np.eye(2)[:1], [1.0], icat=(1e-4, 1e-2, 10.0))],
        [hqp.Equality(np.eye(2)[1:], [2.0], icat=(1e-6, 1e-4, 10.0))],
    ]
    np.testing.assert_allclose(hqp.ICAT().solve(levels).x, [1.0, 2.0], atol=1e-8)


# ------------------------------------------------------------------------------------------
# backends
# ------------------------------------------------------------------------------------------


def test_unknown_backend_lists_the_installed_ones():
    with pytest.raises(hqp.UnknownBackendError) as exc:
        solver = hqp.CascadeQP(backend="no-such-solver")
        solver.solve([[hqp.Equality(np.eye(1), [0.0])]])
    msg = str(exc.value)
    assert "no-such-solver" in msg
    for name in hqp.available_backends():
        assert name in msg
    assert not msg.startswith("'")  # not KeyError's quoted repr


def test_known_but_uninstalled_backend_is_unknown_error():
    missing = next(
        (b for b in ("gurobi", "mosek", "cplex", "xpress") if b not in qpsolvers.available_solvers),
        None,
    )
    if missing is None:
        pytest.skip("every commercial backend is installed")
    with pytest.raises(hqp.UnknownBackendError, match=missing):
        hqp.CascadeQP(backend=missing).solve([[hqp.Equality(np.eye(1), [0.0])]])


def _needs_a_qp_at_level_2():
    """Level 1 is an equality (solvable in closed form); level 2's inequality rows conflict
    with it so that level 2 genuinely needs a QP backend."""
    return [
        [hqp.Equality([[1.0, 1.0, 0.0]], [1.0], name="sum")],
        [
            hqp.Inequality(
                [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                lower=[0.8, 0.8],
                upper=[2.0, 2.0],
                name="both-big",
            )
        ],
        [hqp.Equality(np.eye(3), [2.0, 2.0, 2.0], name="target")],
    ]


def test_backend_returning_nothing_is_recovered_and_reported(monkeypatch):
    backend = "quadprog" if "quadprog" in hqp.available_backends() else hqp.available_backends()[0]
    levels = _needs_a_qp_at_level_2()
    normal = hqp.CascadeQP(backend=backend).solve(levels)
    assert normal.fallbacks == {}

    def failing_solve_problem(problem, solver=None, **kwargs):
        sol = qpsolvers.Solution(problem)
        sol.found = False
        sol.x = None
        return sol

    monkeypatch.setattr(qpsolvers, "solve_problem", failing_solve_problem)
    sol = hqp.CascadeQP(backend=backend).solve(levels)
    assert list(sol.fallbacks) == [1], sol.fallbacks  # level 2, 0-based like sol.slacks
    assert backend in sol.fallbacks[1] and "failed" in sol.fallbacks[1]
    np.testing.assert_allclose(sol.residuals, normal.residuals, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(sol.x, normal.x, atol=1e-10)


def test_backend_exception_is_recovered_and_named_in_the_fallback(monkeypatch):
    backend = "quadprog" if "quadprog" in hqp.available_backends() else hqp.available_backends()[0]
    normal = hqp.CascadeQP(backend=backend).solve(_needs_a_qp_at_level_2())

    def raising_solve_problem(problem, solver=None, **kwargs):
        raise ValueError("constraints are inconsistent")

    monkeypatch.setattr(qpsolvers, "solve_problem", raising_solve_problem)
    sol = hqp.CascadeQP(backend=backend).solve(_needs_a_qp_at_level_2())
    assert "constraints are inconsistent" in sol.fallbacks[1]
    np.testing.assert_allclose(sol.x, normal.x, atol=1e-10)


@pytest.mark.filterwarnings("ignore::UserWarning")  # qpsolvers warns about OSQP's status
def test_osqp_stopped_after_one_iteration_still_gives_the_exact_answer():
    if "osqp" not in hqp.available_backends():
        pytest.skip("osqp is not installed")
    exact = hqp.CascadeQP(backend="quadprog").solve(_needs_a_qp_at_level_2())
    sol = hqp.CascadeQP(backend="osqp", settings={"max_iter": 1}).solve(_needs_a_qp_at_level_2())
    np.testing.assert_allclose(sol.residuals, exact.residuals, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(sol.x, exact.x, atol=1e-9)


# ------------------------------------------------------------------------------------------
# bad input at construction (issue #8, item 8)
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("bad", [1j, "1.0", "a", None, object()], ids=repr)
def test_non_real_targets_are_a_data_type_error_naming_the_task(bad):
    with pytest.raises(hqp.HqpError, match="'t'"):
        hqp.Equality([[1.0, 0.0]], [bad], name="t")


def test_complex_jacobian_is_a_data_type_error_not_silently_truncated():
    with pytest.raises(hqp.DataTypeError, match="complex"):
        hqp.Inequality(np.array([[1.0 + 1e-3j, 0.0]]), upper=[1.0], name="c")


def test_a_task_owns_copies_of_its_arrays():
    J, b = np.eye(2), np.array([1.0, 2.0])
    task = hqp.Equality(J, b)
    J[0, 0], b[0] = 5.0, 7.0
    assert task.J[0, 0] == 1.0 and task.target[0] == 1.0
    with pytest.raises(ValueError):  # read-only: a frozen task cannot be edited through them
        task.J[0, 0] = 3.0


@pytest.mark.parametrize(
    "kwargs",
    [
        {"regularization": -1.0},
        {"regularization": float("nan")},
        {"proximal_refinements": -1},
        {"damping": -1e-3},
        {"settings": {"no_such_setting": 1}},
        {"settings": "eps_abs=1e-9"},
        {"numerics": {"rank_tol": 1e-9}},
    ],
    ids=lambda kw: next(iter(kw)),
)
def test_bad_solver_parameters_raise_at_construction(kwargs):
    backend = "osqp" if "osqp" in hqp.available_backends() else "quadprog"
    with pytest.raises(hqp.ConfigurationError):
        hqp.CascadeQP(backend, **kwargs)


def test_an_unknown_backend_setting_is_named_alone_in_the_error():
    backend = "osqp" if "osqp" in hqp.available_backends() else "quadprog"
    with pytest.raises(hqp.ConfigurationError) as exc:
        hqp.CascadeQP(backend, settings={"no_such_setting": 1})
    assert "['no_such_setting']" in str(exc.value)
    assert "max_iter" not in str(exc.value).split(":")[0]  # hqp's defaults are not blamed


@pytest.mark.parametrize("field", ["rank_tol", "active_tol", "feasibility_tol"])
@pytest.mark.parametrize("value", [0.0, -1e-9, float("inf"), "1e-9"])
def test_bad_numerics_raise_a_configuration_error(field, value):
    with pytest.raises(hqp.ConfigurationError, match=field):
        hqp.CascadeNumerics(**{field: value})


def test_icat_on_entries_of_1e300_raises_an_hqp_error():
    with pytest.raises(hqp.NonFiniteError, match="iCAT"), np.errstate(all="ignore"):
        hqp.ICAT().solve([[hqp.Equality(np.full((1, 2), 1e300), [1.0])]])
