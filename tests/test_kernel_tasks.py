"""Fast task assembly: ``Equality.trusted`` / ``Inequality.trusted`` build the same tasks as the
validating constructors (docs/performance.md), and the scenario tasks use them."""

from __future__ import annotations

import numpy as np

import hqp


def assert_same_task(a, b):
    assert type(a) is type(b) and a.name == b.name and a.icat == b.icat
    for field in ("J", "lower", "upper", "reference", "activation"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)


def test_trusted_equality_is_the_validated_equality():
    J, b, act = np.arange(6.0).reshape(2, 3), np.array([1.0, -2.0]), np.array([0.5, 1.0])
    assert_same_task(
        hqp.Equality.trusted(J, b, name="e", activation=act, icat=(1e-3, 1e-2, 1.0)),
        hqp.Equality(J, b, name="e", activation=act, icat=(1e-3, 1e-2, 1.0)),
    )
    assert_same_task(hqp.Equality.trusted(J, b), hqp.Equality(J, b))


def test_trusted_inequality_is_the_validated_inequality():
    J = np.eye(3)
    for lower, upper, ref in [
        (None, 0.2, None),
        (np.array([-1.0, 0.5, -np.inf]), None, np.array([0.0, 0.1, 0.2])),
        (-0.3, 0.3, 0.1),
        (0.4, 0.9, None),
    ]:
        assert_same_task(
            hqp.Inequality.trusted(J, lower, upper, name="i", reference=ref),
            hqp.Inequality(J, lower, upper, name="i", reference=ref),
        )


def test_trusted_row_is_the_validated_one_row_inequality():
    """``Inequality.trusted_row(J, (lower, upper, reference, activation))``: the task the
    validating constructor builds from the same four numbers (a free side as ±inf)."""
    J = np.array([[0.0, 1.0, -2.0]])
    for lo, up, ref, act in [
        (-np.inf, 0.3, 0.1, 0.5),
        (-0.2, np.inf, 0.0, 1.0),
        (-1.0, 1.0, 0.5, 0.0),
    ]:
        row = hqp.Inequality.trusted_row(J, np.array((lo, up, ref, act)), "r", (1e-3, 1e-2, 1.0))
        checked = hqp.Inequality(J, lo, up, "r", ref, act, (1e-3, 1e-2, 1.0))
        assert_same_task(row, checked)
    # the comparison can fail: reference and activation swapped
    swapped = hqp.Inequality.trusted_row(J, np.array((-1.0, 1.0, 0.25, 0.5)), "r")
    try:
        assert_same_task(swapped, hqp.Inequality(J, -1.0, 1.0, "r", 0.5, 0.25))
    except AssertionError:
        pass
    else:
        raise AssertionError("a swapped reference/activation went unnoticed")


def test_scenario_tasks_build_trusted_tasks_equal_to_validated_ones():
    from hqp.scenarios.tasks import TASK_TYPES, Context

    from hqp import robots

    model = robots.load("robust")
    kin = model.kinematics(np.array([10.5, 37.5, -38, 0.05, -0.06, 0.5]), model.q0)
    ctx = Context(t=0.0, kin=kin, model=model, altitude=2.0, nu_measured=np.zeros(6))
    for kind, cls in TASK_TYPES.items():
        task, _ = cls(kind, model.nv).evaluate(ctx, 0.7)
        if isinstance(task, hqp.Equality):
            checked = hqp.Equality(task.J, task.target, task.name, task.activation, task.icat)
        else:
            checked = hqp.Inequality(
                task.J,
                task.lower,
                task.upper,
                task.name,
                task.reference,
                task.activation,
                task.icat,
            )
        assert_same_task(task, checked)


def test_manipulability_gradient_without_svd_matches_the_regularized_pinv_formula():
    """``Jμ_k = μ tr(∂bJe/∂q_k bJe⁺)``: the normal-equations path (no SVD) against the SVD one,
    and against central differences of μ (docs/tasks.md)."""
    from hqp.robots.kinematics import regularized_pinv

    from hqp import robots

    model = robots.load("robust")
    rng = np.random.default_rng(1)
    eta = np.zeros(6)
    for _ in range(20):
        q = rng.uniform(model.jlmin, model.jlmax)
        kin = model.kinematics(eta, q)
        n = model.n_arm
        svd = kin.manipulability * (
            kin.dbJe_dq.reshape(n, -1) @ regularized_pinv(kin.bJe).T.reshape(-1)
        )
        got = kin.manipulability_jacobian[0, :n]
        np.testing.assert_allclose(got, svd, rtol=0, atol=1e-10 * (1 + np.abs(svd).max()))
        h = 1e-6
        fd = [
            (
                model.kinematics(eta, q + h * e).manipulability
                - model.kinematics(eta, q - h * e).manipulability
            )
            / (2 * h)
            for e in np.eye(n)
        ]
        np.testing.assert_allclose(got, fd, atol=1e-6)
