"""iCAT (docs/icat.md): bell functions, regularised pseudo-inverses, icat_task, ICAT().solve, and
the
rotation helpers. Expected values are computed by hand / in closed form in the tests; a literal
transcription of docs/icat.md in references.py is used only for randomised comparisons.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import references as R

import hqp

LAM, THR, ETA = 1e-4, 1e-2, 10.0


# ------------------------------------------------------------------------------------------
# closed forms used by the hand cases
# ------------------------------------------------------------------------------------------


def p_reg(s, lam=LAM, thr=THR):
    """docs/icat.md: p = Dec(0, thr, 0, lam, s) = lam (cos(pi s / thr)/2 + 1/2) for 0 <= s < thr,
    else 0."""
    return lam * (0.5 * math.cos(math.pi * s / thr) + 0.5) if s < thr else 0.0


def scalar_reg_inv(s, lam=LAM, thr=THR):
    """RegPinv of the 1x1 matrix [s]: s / (s^2 + p(|s|))."""
    return s / (s * s + p_reg(abs(s), lam, thr))


def scalar_icat_task(a, j, q, rho, xdot, lam=LAM, thr=THR, eta=ETA):
    """icat_task for n = m = 1 written out by hand (X = j q; M = X^2 a + eta (1 - q)^2)."""
    X = j * q
    P1 = (
        scalar_reg_inv(X * X * a * a + X * X * (1 - a) * a + eta * (1 - q) ** 2, lam, thr)
        * X
        * a
        * a
    )
    P2 = scalar_reg_inv(X * X * a * a + X * X * (1 - a) * a, lam, thr) * X * a * a
    Q = q * (1 - P2 * X)
    W = X * P1
    return Q, (1 - q * P2 * W * j) * rho + q * P2 * W * xdot


def rot(axis, angle):
    u = np.asarray(axis, dtype=float)
    u = u / np.linalg.norm(u)
    K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def as_mat(Q):
    return np.atleast_2d(np.asarray(Q, dtype=float))


# ------------------------------------------------------------------------------------------
# bell functions
# ------------------------------------------------------------------------------------------


def test_inc_and_dec_at_endpoints_midpoint_and_quarter_points():
    x = np.array([-1.0, 0.0, 0.25, 0.5, 0.75, 1.0, 2.0])
    c = math.cos(math.pi / 4)
    inc_expected = [0.0, 0.0, 0.5 - 0.5 * c, 0.5, 0.5 + 0.5 * c, 1.0, 1.0]
    dec_expected = [1.0, 1.0, 0.5 + 0.5 * c, 0.5, 0.5 - 0.5 * c, 0.0, 0.0]
    np.testing.assert_allclose(hqp.inc(0.0, 1.0, 0.0, 1.0, x), inc_expected, atol=1e-15)
    np.testing.assert_allclose(hqp.dec(0.0, 1.0, 0.0, 1.0, x), dec_expected, atol=1e-15)


def test_bells_with_general_ranges():
    # midpoint of [1, 3] -> halfway between ymin = 2 and ymax = 5
    assert float(hqp.inc(1.0, 3.0, 2.0, 5.0, 2.0)) == pytest.approx(3.5, abs=1e-14)
    assert float(hqp.dec(1.0, 3.0, 2.0, 5.0, 2.0)) == pytest.approx(3.5, abs=1e-14)
    assert float(hqp.inc(1.0, 3.0, 2.0, 5.0, 1.0)) == pytest.approx(2.0, abs=1e-14)
    assert float(hqp.inc(1.0, 3.0, 2.0, 5.0, 3.0)) == pytest.approx(5.0, abs=1e-14)
    assert float(hqp.dec(1.0, 3.0, 2.0, 5.0, 1.0)) == pytest.approx(5.0, abs=1e-14)
    assert float(hqp.dec(1.0, 3.0, 2.0, 5.0, 3.0)) == pytest.approx(2.0, abs=1e-14)
    # the dec of docs/icat.md used by RegPinv: Dec(0, thr, 0, lam, s)
    assert float(hqp.dec(0.0, THR, 0.0, LAM, 0.0)) == pytest.approx(LAM, rel=1e-15)
    assert float(hqp.dec(0.0, THR, 0.0, LAM, THR / 2)) == pytest.approx(LAM / 2, rel=1e-14)


def test_bells_are_vectorised_and_complementary():
    x = np.linspace(-0.5, 1.5, 41)
    i = np.asarray(hqp.inc(0.0, 1.0, 0.0, 1.0, x))
    d = np.asarray(hqp.dec(0.0, 1.0, 0.0, 1.0, x))
    assert i.shape == x.shape and d.shape == x.shape
    np.testing.assert_allclose(i + d, 1.0, atol=1e-15)
    assert np.all(np.diff(i) >= -1e-15) and np.all(np.diff(d) <= 1e-15)


# ------------------------------------------------------------------------------------------
# regularised pseudo-inverses
# ------------------------------------------------------------------------------------------


def test_reg_pinv_equals_pinv_when_singular_values_exceed_threshold():
    rng = np.random.default_rng(3)
    U, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    V, _ = np.linalg.qr(rng.standard_normal((4, 4)))
    M = U @ np.diag([2.0, 0.7, 0.05]) @ V[:3]  # smallest singular value 5 * threshold
    np.testing.assert_allclose(hqp.reg_pinv(M, LAM, THR), np.linalg.pinv(M), atol=1e-12)


def test_reg_pinv_maps_exact_zero_singular_values_to_zero():
    M = np.array([[1.0, 1.0], [1.0, 1.0]])  # singular values 2 and 0
    np.testing.assert_allclose(hqp.reg_pinv(M, LAM, THR), M / 4.0, atol=1e-15)


@pytest.mark.parametrize("s", [1e-12, 1e-8, 1e-6, 1e-4, 1e-3, 5e-3, 9e-3, 9.99e-3, 1e-2, 0.1])
def test_reg_pinv_small_singular_value_closed_form_and_bounded(s):
    got = np.asarray(hqp.reg_pinv(np.diag([1.0, s]), LAM, THR))
    np.testing.assert_allclose(got, np.diag([1.0, s / (s * s + p_reg(s))]), rtol=1e-12, atol=1e-18)
    # bounded, unlike the ordinary pseudo-inverse (1/s up to 1e12 here): the damped inverse
    # s / (s^2 + p(s)) never exceeds ~1.1/thr on (0, thr] and is 1/s above it
    assert np.max(np.abs(got)) <= max(1.0, 1.2 / THR)


def test_icat_pinv_with_full_activation_and_identity_q_is_the_pseudo_inverse():
    rng = np.random.default_rng(4)
    X = rng.standard_normal((2, 4))
    got = hqp.icat_pinv(X, np.ones(2), np.eye(4), LAM, THR, ETA)
    np.testing.assert_allclose(got, np.linalg.pinv(X), atol=1e-10)


def test_icat_pinv_with_zero_activation_is_zero():
    rng = np.random.default_rng(5)
    X = rng.standard_normal((2, 3))
    Q = np.diag([1.0, 0.5, 0.0])
    np.testing.assert_allclose(hqp.icat_pinv(X, np.zeros(2), Q, LAM, THR, ETA), 0.0, atol=1e-15)


def test_icat_pinv_accepts_activation_vector_or_matrix():
    rng = np.random.default_rng(6)
    X = rng.standard_normal((2, 3))
    a = np.array([0.3, 0.8])
    Q = np.eye(3) - np.outer([1, 0, 0], [1, 0, 0]) * 0.5
    np.testing.assert_allclose(
        hqp.icat_pinv(X, a, Q, LAM, THR, ETA),
        hqp.icat_pinv(X, np.diag(a), Q, LAM, THR, ETA),
        atol=1e-15,
    )


# ------------------------------------------------------------------------------------------
# icat_task: hand cases
# ------------------------------------------------------------------------------------------


def test_icat_task_1d_half_activation_by_hand():
    # j = 2, a = 0.5, q = 1: M = j^2 a = 2 >= thr, P1 = P2 = a / j = 0.25,
    # Q = 1 - a = 0.5, W = X P1 = a = 0.5, rho = a^2 xdot / j = 0.25 * 3 / 2 = 0.375
    Q, rho = hqp.icat_task(
        np.array([0.5]), np.array([[2.0]]), np.eye(1), np.zeros(1), np.array([3.0])
    )
    np.testing.assert_allclose(as_mat(Q), [[0.5]], atol=1e-14)
    np.testing.assert_allclose(np.ravel(rho), [0.375], atol=1e-14)


def test_icat_task_1d_full_activation_is_division():
    Q, rho = hqp.icat_task(
        np.array([1.0]), np.array([[4.0]]), np.eye(1), np.zeros(1), np.array([2.0])
    )
    np.testing.assert_allclose(as_mat(Q), [[0.0]], atol=1e-15)
    np.testing.assert_allclose(np.ravel(rho), [0.5], atol=1e-15)


def test_icat_task_1d_regularised_below_threshold():
    # j = 0.05: sigma = j^2 = 2.5e-3 < thr, so p = lam (cos(pi/4)/2 + 1/2) damps the inverse
    j, xdot = 0.05, 1.0
    sigma = j * j
    inv = sigma / (sigma**2 + LAM * (0.5 * math.cos(math.pi * 0.25) + 0.5))
    P = inv * j
    Q_exp, rho_exp = 1 - P * j, P * (j * P) * xdot
    Q, rho = hqp.icat_task(
        np.array([1.0]), np.array([[j]]), np.eye(1), np.zeros(1), np.array([xdot])
    )
    np.testing.assert_allclose(as_mat(Q), [[Q_exp]], rtol=1e-12)
    np.testing.assert_allclose(np.ravel(rho), [rho_exp], rtol=1e-12)
    assert rho_exp < xdot / j  # damped with respect to the exact inverse (= 20)


def test_icat_task_1d_second_task_uses_the_eta_term():
    # after the half-active first task Q = 0.5, rho = 0.375; a second task j = 1, a = 1, xdot = 1:
    # P1 = (0.25 + eta 0.25)^-1 0.5 = 0.5 / 2.75, P2 = 0.25^-1 0.5 = 2
    Q, rho = hqp.icat_task(
        np.array([1.0]), np.array([[1.0]]), 0.5 * np.eye(1), np.array([0.375]), np.array([1.0])
    )
    P1, P2, X = 0.5 / 2.75, 2.0, 0.5
    W = X * P1
    np.testing.assert_allclose(as_mat(Q), [[0.5 * (1 - P2 * X)]], atol=1e-14)
    np.testing.assert_allclose(
        np.ravel(rho), [(1 - 0.5 * P2 * W) * 0.375 + 0.5 * P2 * W], rtol=1e-12
    )
    Qs, rhos = scalar_icat_task(1.0, 1.0, 0.5, 0.375, 1.0)
    np.testing.assert_allclose(np.ravel(rho), [rhos], rtol=1e-12)
    np.testing.assert_allclose(as_mat(Q), [[Qs]], atol=1e-14)


@pytest.mark.parametrize(
    ("a", "j", "q", "rho", "xdot"),
    [
        (1.0, 2.0, 1.0, 0.0, 1.0),
        (0.3, 1.5, 1.0, 0.2, -1.0),
        (0.7, 0.08, 1.0, 0.0, 0.5),
        (0.9, 1.2, 0.4, 0.1, 2.0),
    ],
)
def test_icat_task_scalar_closed_form(a, j, q, rho, xdot):
    Qe, rhoe = scalar_icat_task(a, j, q, rho, xdot)
    Q, r = hqp.icat_task(
        np.array([a]), np.array([[j]]), q * np.eye(1), np.array([rho]), np.array([xdot])
    )
    np.testing.assert_allclose(as_mat(Q), [[Qe]], rtol=1e-11, atol=1e-14)
    np.testing.assert_allclose(np.ravel(r), [rhoe], rtol=1e-11, atol=1e-14)


def test_icat_task_2d_sum_then_coordinate_by_hand():
    # task 1: x + y = 3 -> rho = (1.5, 1.5), Q = [[.5, -.5], [-.5, .5]]
    Q1, rho1 = hqp.icat_task(
        np.ones(1), np.array([[1.0, 1.0]]), np.eye(2), np.zeros(2), np.array([3.0])
    )
    np.testing.assert_allclose(as_mat(Q1), [[0.5, -0.5], [-0.5, 0.5]], atol=1e-14)
    np.testing.assert_allclose(rho1, [1.5, 1.5], atol=1e-14)
    # task 2: x = 1 in the remaining nullspace: M for P1 = P_perp / 2 + eta P_par (eigenvalues
    # 1/2 and 10, both above threshold), P1 = P2 = (1, -1), W = 1, new Q = 0, rho = (1, 2)
    Q2, rho2 = hqp.icat_task(np.ones(1), np.array([[1.0, 0.0]]), as_mat(Q1), rho1, np.array([1.0]))
    np.testing.assert_allclose(as_mat(Q2), np.zeros((2, 2)), atol=1e-14)
    np.testing.assert_allclose(rho2, [1.0, 2.0], atol=1e-13)


def test_icat_task_2d_decoupled_diagonal_with_partial_activation():
    # J = diag(2, 1), A = diag(1, 0.5): M = J^T A J = diag(4, 0.5), P = diag(a / j) = diag(.5, .5)
    # Q = diag(1 - a) = diag(0, 0.5), rho_i = a_i^2 xdot_i / j_i = (1 * 4 / 2, 0.25 * 2 / 1)
    Q, rho = hqp.icat_task(
        np.array([1.0, 0.5]), np.diag([2.0, 1.0]), np.eye(2), np.zeros(2), np.array([4.0, 2.0])
    )
    np.testing.assert_allclose(as_mat(Q), np.diag([0.0, 0.5]), atol=1e-14)
    np.testing.assert_allclose(rho, [2.0, 0.5], atol=1e-14)


def test_icat_task_zero_activation_leaves_rho_and_q_unchanged():
    rng = np.random.default_rng(8)
    J = rng.standard_normal((2, 4))
    Q0 = np.eye(4) - np.outer([1, 0, 0, 0], [1, 0, 0, 0])
    rho0 = rng.standard_normal(4)
    Q, rho = hqp.icat_task(np.zeros(2), J, Q0, rho0, np.array([5.0, -3.0]))
    np.testing.assert_allclose(as_mat(Q), Q0, atol=1e-15)
    np.testing.assert_allclose(rho, rho0, atol=1e-15)


def test_icat_task_accepts_activation_vector_or_matrix():
    rng = np.random.default_rng(9)
    J = rng.standard_normal((2, 3))
    a = np.array([0.2, 0.9])
    rho0 = rng.standard_normal(3)
    Qv, rv = hqp.icat_task(a, J, np.eye(3), rho0, np.array([1.0, 2.0]))
    Qm, rm = hqp.icat_task(np.diag(a), J, np.eye(3), rho0, np.array([1.0, 2.0]))
    np.testing.assert_allclose(as_mat(Qv), as_mat(Qm), atol=1e-15)
    np.testing.assert_allclose(rv, rm, atol=1e-15)


@pytest.mark.parametrize("seed", range(6))
def test_icat_task_matches_spec_transcription_on_random_partial_activations(seed):
    rng = np.random.default_rng(100 + seed)
    n, m = 5, int(rng.integers(1, 4))
    J = rng.standard_normal((m, n))
    a = rng.uniform(0.0, 1.0, m)
    a[0] = rng.choice([0.0, 1.0, a[0]])
    Q0 = np.eye(n)
    rho0 = np.zeros(n)
    if seed % 2:  # a realistic previous task
        Q0, rho0 = R.spec_icat_task(
            np.ones(2), rng.standard_normal((2, n)), Q0, rho0, rng.standard_normal(2)
        )
    xdot = rng.standard_normal(m)
    Qe, re = R.spec_icat_task(a, J, Q0, rho0, xdot)
    Q, r = hqp.icat_task(a, J, Q0, rho0, xdot)
    np.testing.assert_allclose(as_mat(Q), Qe, atol=1e-10)
    np.testing.assert_allclose(r, re, atol=1e-10)


def test_icat_task_full_activation_well_conditioned_is_the_pseudo_inverse_solution():
    # Q = I and singular values of J J^T (>= 0.09) far above thr: p = 0 and the eta term
    # vanishes (I - Q = 0), so rho = J^+ xdot and Q = I - J^+ J to round-off
    rng = np.random.default_rng(10)
    U, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    V, _ = np.linalg.qr(rng.standard_normal((5, 5)))
    J = U @ np.diag([1.5, 0.8, 0.3]) @ V[:3]
    xdot = rng.standard_normal(3)
    Q, rho = hqp.icat_task(np.ones(3), J, np.eye(5), np.zeros(5), xdot)
    Jp = np.linalg.pinv(J)
    np.testing.assert_allclose(rho, Jp @ xdot, atol=1e-9)
    np.testing.assert_allclose(as_mat(Q), np.eye(5) - Jp @ J, atol=1e-9)


# ------------------------------------------------------------------------------------------
# ICAT().solve
# ------------------------------------------------------------------------------------------


def _well_conditioned_two_level_stack(seed, n=5, m1=2, m2=3):
    """Two equality levels whose projected Jacobians have singular values in [0.5, ~3]."""
    rng = np.random.default_rng(seed)
    while True:
        J1 = rng.standard_normal((m1, n))
        J2 = rng.standard_normal((m2, n))
        ref = R.nullspace_recursion([(J1, np.zeros(m1)), (J2, np.zeros(m2))])
        if min(ref.info["min_nonzero_singular_value"]) > 0.5:
            return J1, rng.standard_normal(m1), J2, rng.standard_normal(m2)


@pytest.mark.parametrize("seed", range(5))
def test_icat_solve_equals_nullspace_solution_when_well_conditioned_and_fully_active(seed):
    """With full activation and every non-zero singular value of X_k^T X_k = (J_k Q)^T (J_k Q)
    above thr (here >= 0.25), RegPinv is the exact pseudo-inverse (p = 0) and, Q being an
    orthogonal projector, the eta (I-Q)^T(I-Q) term only acts on range(I - Q), where X_k^T is
    zero: every task step is x += (J_k Q)^+ (xdot_k - J_k x). The damping task then has
    M = Q + eta (I - Q) (eigenvalues 1 and 10, no regularisation) and W = Q, and changes rho
    by Q P2 Q rho = 0 because the nullspace solution is orthogonal to range(Q). So the damping
    effect is not ~lam = 1e-4 but round-off only (the regularisation of numerically-zero
    singular values ~1e-16 contributes ~1e-16/lam = 1e-12). Tolerance 1e-8."""
    J1, b1, J2, b2 = _well_conditioned_two_level_stack(
        seed
    )  # level 2 is overdetermined (3 > 5 - 2)
    ref = R.nullspace_recursion([(J1, b1), (J2, b2)])
    levels = [[hqp.Equality(J1, b1, name="t1")], [hqp.Equality(J2, b2, name="t2")]]
    sol = hqp.ICAT().solve(levels)
    np.testing.assert_allclose(sol.x, ref.x, atol=1e-8)
    assert len(sol.slacks) == 2 and len(sol.residuals) == 2 and len(sol.status) == 2
    for k in range(2):
        np.testing.assert_allclose(sol.slacks[k], ref.slacks[k], atol=1e-8)
        assert sol.residuals[k] == pytest.approx(ref.residuals[k], abs=1e-8)
    assert isinstance(sol.backend, str) and isinstance(sol.solve_time, float)


def test_icat_solve_with_free_nullspace_keeps_the_minimum_norm_solution():
    # 1 task row on 3 variables: the damping task must not move the min-norm solution
    J = np.array([[1.0, 2.0, 2.0]])
    sol = hqp.ICAT().solve([[hqp.Equality(J, [3.0])]])
    np.testing.assert_allclose(sol.x, np.linalg.pinv(J) @ [3.0], atol=1e-10)


def test_icat_solve_stacks_a_levels_tasks_in_order():
    rng = np.random.default_rng(11)
    J1, J2 = rng.standard_normal((1, 4)), rng.standard_normal((2, 4))
    b1, b2 = rng.standard_normal(1), rng.standard_normal(2)
    one = hqp.ICAT().solve([[hqp.Equality(np.vstack([J1, J2]), np.concatenate([b1, b2]))]])
    two = hqp.ICAT().solve([[hqp.Equality(J1, b1), hqp.Equality(J2, b2)]])
    np.testing.assert_allclose(one.x, two.x, atol=1e-12)
    np.testing.assert_allclose(
        two.slacks[0], np.concatenate([J1 @ two.x - b1, J2 @ two.x - b2]), atol=1e-12
    )


def test_icat_solve_tracks_inequality_reference_when_active():
    # an active inequality row is tracked at its reference rate (docs/icat.md, docs/tasks.md)
    J = np.array([[1.0, 0.0]])
    task = hqp.Inequality(J, lower=[-1.0], upper=[1.0], reference=[0.3], activation=[1.0])
    sol = hqp.ICAT().solve([[task]])
    np.testing.assert_allclose(sol.x, [0.3, 0.0], atol=1e-10)


def test_icat_solve_zero_activation_task_is_ignored():
    J1 = np.array([[1.0, 0.0]])
    J2 = np.array([[0.0, 1.0]])
    sol = hqp.ICAT().solve([[hqp.Equality(J1, [5.0], activation=[0.0])], [hqp.Equality(J2, [2.0])]])
    np.testing.assert_allclose(sol.x, [0.0, 2.0], atol=1e-10)


# ------------------------------------------------------------------------------------------
# saturate and rotations
# ------------------------------------------------------------------------------------------


def test_saturate_scales_the_whole_vector():
    np.testing.assert_allclose(hqp.saturate(np.array([3.0, -4.0]), 2.0), [1.5, -2.0], atol=1e-15)
    np.testing.assert_allclose(hqp.saturate(np.array([0.1, -0.2]), 2.0), [0.1, -0.2], atol=1e-15)
    np.testing.assert_allclose(hqp.saturate(np.array([2.0, -1.0]), 2.0), [2.0, -1.0], atol=1e-15)


@pytest.mark.parametrize(
    ("axis", "angle"),
    [([0, 0, 1], 0.3), ([1, 2, -1], 1.2), ([0.3, -0.5, 0.8], 2.9), ([1, 0, 0], math.pi / 2)],
)
def test_versor_lemma_returns_angle_times_axis(axis, angle):
    u = np.asarray(axis, float) / np.linalg.norm(axis)
    np.testing.assert_allclose(hqp.versor_lemma(np.eye(3), rot(u, angle)), angle * u, atol=1e-12)
    # with R1 != I: R2 = R1 rot(u, angle) gives angle * R1 u (the axis in R1's parent frame)
    R1 = rot([1.0, -1.0, 0.5], 0.7)
    np.testing.assert_allclose(hqp.versor_lemma(R1, R1 @ rot(u, angle)), angle * R1 @ u, atol=1e-12)


def test_versor_lemma_identical_rotations_give_zero():
    R1 = rot([1.0, 2.0, 3.0], 0.4)
    np.testing.assert_allclose(hqp.versor_lemma(R1, R1), np.zeros(3), atol=1e-15)


def test_versor_lemma_180_degree_branch():
    # R1 = I, R2 = rot(z, pi) = diag(-1, -1, 1): R1 + R2 = diag(0, 0, 2), largest column e_z
    np.testing.assert_allclose(
        hqp.versor_lemma(np.eye(3), np.diag([-1.0, -1.0, 1.0])), [0.0, 0.0, math.pi], atol=1e-12
    )
    # about u = (1, 1, 0)/sqrt(2): R1 + R2 = 2 u u^T, whose largest columns are along u
    u = np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0)
    R2 = 2 * np.outer(u, u) - np.eye(3)
    got = hqp.versor_lemma(np.eye(3), R2)
    assert np.linalg.norm(got) == pytest.approx(math.pi, abs=1e-12)
    np.testing.assert_allclose(got, math.pi * u, atol=1e-12)


def test_cart_error_is_negated_versor_lemma_and_position_difference():
    R1, R2 = rot([0, 1, 0], 0.5), rot([1, 1, 1], -0.4)
    T1, T2 = np.eye(4), np.eye(4)
    T1[:3, :3], T1[:3, 3] = R1, [1.0, 2.0, 3.0]
    T2[:3, :3], T2[:3, 3] = R2, [0.5, -1.0, 4.0]
    ang, lin = hqp.cart_error(T1, T2)
    np.testing.assert_allclose(ang, -np.asarray(hqp.versor_lemma(R1, R2)), atol=1e-15)
    np.testing.assert_allclose(lin, [0.5, 3.0, -1.0], atol=1e-15)
    # and for R2 = R1 rot(u, th): ang = -th R1 u
    u = np.array([0.0, 0.0, 1.0])
    T2[:3, :3] = R1 @ rot(u, 0.25)
    ang, _ = hqp.cart_error(T1, T2)
    np.testing.assert_allclose(ang, -0.25 * R1 @ u, atol=1e-12)


def test_reduced_versor_lemma():
    ex, ey, ez = np.eye(3)
    np.testing.assert_allclose(hqp.reduced_versor_lemma(ex, ey), ez * math.pi / 2, atol=1e-15)
    b = np.array([math.cos(0.3), math.sin(0.3), 0.0])
    np.testing.assert_allclose(hqp.reduced_versor_lemma(ex, b), ez * 0.3, atol=1e-14)
    np.testing.assert_allclose(hqp.reduced_versor_lemma(ex, ex), np.zeros(3), atol=0)
    np.testing.assert_allclose(hqp.reduced_versor_lemma(ex, -ex), np.zeros(3), atol=0)


def test_an_empty_level_asks_for_nothing_in_both_icat_solvers():
    from hqp.icat_fast import FastICAT

    J = np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 1.0]])
    top = [hqp.Equality(J[:1], [1.0])]
    low = [hqp.Inequality(J[1:], lower=[0.5], activation=[0.7])]
    without = hqp.ICAT().solve([top, low]).x
    for solver in (hqp.ICAT(), FastICAT()):
        got = solver.solve([[], top, [], low, []])
        # FastICAT answers such a stack through hqp.ICAT or its kernel (equal to 1e-12)
        np.testing.assert_allclose(got.x, without, rtol=1e-12, atol=1e-12)
        assert [w.shape for w in got.slacks] == [(0,), (1,), (0,), (1,), (0,)]
    np.testing.assert_array_equal(hqp.ICAT().solve([[], top, [], low, []]).x, without)
