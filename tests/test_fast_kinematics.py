"""Fast kinematics and task assembly (docs/performance.md): the closed-form manipulability
gradient, the Cholesky manipulability, the trusted kinematics and the float helpers of the task
catalogue give what their references give."""

from __future__ import annotations

import numpy as np
import pytest
from hqp.robots.kinematics import manipulability_gradient, regularized_pinv
from hqp.scenarios.task_base import dec01, inc01, saturated, versor_lemma_floats

from hqp import robots
from hqp.bells import dec, inc
from hqp.rotations import saturate, versor_lemma

#: Agreement of two evaluations of one formula in different operation orders (relative).
ROUND_OFF = 1e-12
ROBOTS = [("robust", "maris"), ("dexrov", "maris"), ("robust", "panda"), ("dexrov", "xarm7")]


def _hessian_gradient(kin, n):
    """The reference: ``μ tr(∂bJe/∂q_k bJe⁺)`` from Pinocchio's kinematic Hessian and the SVD."""
    return kin.manipulability * (
        kin.dbJe_dq.reshape(n, -1) @ regularized_pinv(kin.bJe).T.reshape(-1)
    )


@pytest.mark.parametrize(("name", "arm"), ROBOTS)
def test_closed_form_manipulability_gradient_is_the_kinematic_hessian_formula(name, arm):
    model = robots.load(name, arm=arm)
    rng = np.random.default_rng(3)
    n = model.n_arm
    for _ in range(25):
        kin = model.kinematics(rng.normal(size=6), rng.uniform(model.jlmin, model.jlmax))
        ref = _hessian_gradient(kin, n)
        got = kin.manipulability_jacobian[0]
        np.testing.assert_allclose(got[:n], ref, rtol=0, atol=ROUND_OFF * (1 + np.abs(ref).max()))
        np.testing.assert_array_equal(got[n:], 0.0)


def test_closed_form_gradient_near_a_singularity_takes_the_regularized_pinv():
    """At a stretched (singular) arm the SVD path is used; the closed form still sums the same
    trace as the Hessian formula."""
    model = robots.load("robust")
    kin = model.kinematics(np.zeros(6), np.zeros(model.n_arm))
    assert kin.manipulability < 1e-6  # the test is about this branch
    ref = _hessian_gradient(kin, model.n_arm)
    np.testing.assert_allclose(
        kin.manipulability_jacobian[0, : model.n_arm], ref, rtol=0, atol=ROUND_OFF
    )


def test_closed_form_gradient_matches_finite_differences_and_needs_both_sums():
    model = robots.load("dexrov")
    rng = np.random.default_rng(5)
    n, h = model.n_arm, 1e-6
    for _ in range(10):
        eta, q = np.zeros(6), rng.uniform(model.jlmin, model.jlmax)
        kin = model.kinematics(eta, q)
        got = kin.manipulability_jacobian[0, :n]
        fd = np.array(
            [
                (
                    model.kinematics(eta, q + h * e).manipulability
                    - model.kinematics(eta, q - h * e).manipulability
                )
                / (2 * h)
                for e in np.eye(n)
            ]
        )
        np.testing.assert_allclose(got, fd, rtol=0, atol=1e-7)
    # negative control: without the end-point term (joints after j) the formula is wrong
    X = regularized_pinv(kin.bJe).T
    Je = kin.bJe.copy()
    partial = manipulability_gradient(np.vstack([Je[:3], 0 * Je[3:]]), X, kin.manipulability)
    assert np.abs(partial - got).max() > 1e-3


@pytest.mark.parametrize(("name", "arm"), ROBOTS[:2])
def test_cholesky_manipulability_is_the_determinant(name, arm):
    model = robots.load(name, arm=arm)
    rng = np.random.default_rng(11)
    for _ in range(25):
        kin = model.kinematics(np.zeros(6), rng.uniform(model.jlmin, model.jlmax))
        J = kin.bJe
        det = np.sqrt(max(np.linalg.det(J @ J.T), 0.0))
        # relative to μ at the robot's typical size (≥ 0.02 in the missions): det by LU and by
        # Cholesky differ by κ(G)·ε in relative terms on their own
        assert abs(kin.manipulability - det) <= ROUND_OFF * max(det, 0.01)


def test_trusted_kinematics_is_the_validated_kinematics():
    model = robots.load("robust")
    eta, q = np.array([10.5, 37.5, -38.0, 0.05, -0.06, 0.5]), model.q0 + 0.1
    a, b = model.kinematics(eta, q), model.trusted_kinematics(eta.copy(), q.copy())
    for attr in ("vTt", "vTe", "wTt", "bJe", "tool_jacobian", "manipulability_jacobian"):
        np.testing.assert_array_equal(getattr(a, attr), getattr(b, attr), err_msg=attr)
    model.kinematics(eta, q + 0.5)  # another state later: a's arrays are its own
    np.testing.assert_array_equal(a.bJe, b.bJe)


def test_float_versor_lemma_is_the_reference_versor_lemma():
    rng = np.random.default_rng(2)
    rotations = [robots.rot(*rng.uniform(-np.pi, np.pi, 3)) for _ in range(50)]
    R = rotations[0]
    near = [R, R @ robots.rot(1e-8, 0, 0), R @ robots.rot(np.pi, 0, 0), R @ robots.rot(0, 0, 3.0)]
    pairs = list(zip(rotations[:-1], rotations[1:], strict=True)) + [(R, Rn) for Rn in near]
    for R1, R2 in pairs:
        np.testing.assert_allclose(versor_lemma_floats(R1, R2), versor_lemma(R1, R2), atol=1e-13)


def test_float_saturation_is_the_reference_saturation():
    for values in ([0.1, -0.7, 0.3], [0.1, 0.2, 0.05], [-2.0, 2.0, 0.0]):
        assert saturated(values, 0.5) == saturate(values, 0.5).tolist()


#: The compiled bJe against numpy's BLAS product: the two round differently (fused multiply-adds
#: in OpenBLAS), a few ulp of the largest entry (relative to it).
FLANGE_ROUND_OFF = 1e-14


def _flange_jacobians(count, seed):
    """(compiled bJe, numpy bJe) on random joint configurations of every robot/arm pair."""
    from hqp.robots._manipulability_kernel import flange_jacobian

    rng = np.random.default_rng(seed)
    for i in range(count):
        model = robots.load(*ROBOTS[i % len(ROBOTS)])
        kin = model.kinematics(np.zeros(6), rng.uniform(model.jlmin - 0.2, model.jlmax + 0.2))
        fast = np.empty((6, model.n_arm))
        flange_jacobian(kin._J_flange, model._bRv6, fast)
        yield fast, kin.bJe, (kin._J_flange, model._bRv6, flange_jacobian)


def test_compiled_flange_jacobian_is_bJe_to_round_off():
    for fast, slow, _ in _flange_jacobians(400, 4):
        assert np.abs(fast - slow).max() <= FLANGE_ROUND_OFF * np.abs(slow).max()


def test_compiled_flange_jacobian_comparison_catches_a_1e12_error():
    for fast, slow, _ in _flange_jacobians(40, 5):
        i = np.unravel_index(np.argmax(np.abs(slow)), slow.shape)
        fast[i] *= 1.0 + 1e-12
        assert np.abs(fast - slow).max() > FLANGE_ROUND_OFF * np.abs(slow).max()


def test_compiled_flange_jacobian_is_its_python_function_bit_for_bit():
    for fast, _, (J, bRv6, kernel) in _flange_jacobians(40, 6):
        slow = np.empty_like(fast)
        kernel.py_func(J, bRv6, slow)
        assert fast.tobytes() == slow.tobytes()


def test_float_bells_are_hqp_bells_bit_for_bit():
    rng = np.random.default_rng(8)
    for _ in range(2000):
        lo = float(rng.uniform(-2.0, 2.0))
        hi = lo + float(rng.choice([rng.uniform(1e-6, 3.0), 1]))  # an int width too
        x = float(rng.choice([rng.uniform(lo - 1.0, hi + 1.0), lo, hi]))
        assert inc01(lo, hi, x).hex() == float(inc(lo, hi, 0.0, 1.0, x)).hex()
        assert dec01(lo, hi, x).hex() == float(dec(lo, hi, 0.0, 1.0, x)).hex()
