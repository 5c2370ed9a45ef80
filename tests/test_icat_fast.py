"""FastICAT (hqp/icat_fast.py) against the faithful iCAT (hqp/icat.py) and docs/icat.md.

The fast path replaces each SVD of a symmetric positive semi-definite matrix by an
eigendecomposition and compiles the step; it must give the same ẏ to ``ICAT_FAST_TOL``
(relative to ``1 + ‖ẏ‖∞``): round-off, not a different formula.
"""

from __future__ import annotations

import numpy as np
import pytest
import references as R
from hqp.bench.stack_speed import uvms_like_stack

import hqp
from hqp.icat_fast import FastICAT

ICAT_FAST_TOL = 1e-12


def with_activations(levels, rng):
    """The same rows with activations in [0, 1] (some rows fully off, some in transition)."""
    out = []
    for level in levels:
        tasks = []
        for t in level:
            a = rng.choice([0.0, 0.3, 1.0], t.m) if rng.random() < 0.5 else rng.uniform(0, 1, t.m)
            if isinstance(t, hqp.Equality):
                tasks.append(hqp.Equality(t.J, t.target, activation=a))
            else:
                tasks.append(hqp.Inequality(t.J, t.lower, t.upper, activation=a))
        out.append(tasks)
    return out


def assert_same_step(levels):
    ref, got = hqp.ICAT().solve(levels), FastICAT().solve(levels)
    scale = 1.0 + np.abs(ref.x).max()
    assert np.abs(got.x - ref.x).max() <= ICAT_FAST_TOL * scale
    np.testing.assert_allclose(got.extras["Q"], ref.extras["Q"], atol=ICAT_FAST_TOL * scale)
    for a, b in zip(got.slacks, ref.slacks, strict=True):
        np.testing.assert_allclose(a, b, atol=ICAT_FAST_TOL * scale)
    assert got.extras["kernel"] == "numba"


@pytest.mark.parametrize("seed", range(20))
def test_fast_icat_gives_the_reference_step_on_uvms_like_stacks(seed):
    rng = np.random.default_rng(seed)
    assert_same_step(with_activations(uvms_like_stack(seed), rng))


@pytest.mark.parametrize("kind", ("projected", "dependent", "conflict", "empty-null", "all"))
def test_fast_icat_gives_the_reference_step_on_rank_deficient_stacks(kind):
    stack = R.rank_deficient_equality_stack(0, kind)
    assert_same_step([[hqp.Equality(J, b)] for J, b in stack])


def test_fast_icat_matches_the_spec_transcription():
    """docs/icat.md written out literally (tests/references.py), one task after another."""
    rng = np.random.default_rng(4)
    levels = with_activations(uvms_like_stack(4), rng)
    n = 13
    Q, rho = np.eye(n), np.zeros(n)
    for level in levels:
        (t,) = level
        Q, rho = R.spec_icat_task(t.activation, t.J, Q, rho, t.reference, *t.icat)
    Q, rho = R.spec_icat_task(np.ones(n), np.eye(n), Q, rho, np.zeros(n), *hqp.DEFAULT_ICAT_PARAMS)
    got = FastICAT().solve(levels).x
    assert np.abs(got - rho).max() <= 1e-10 * (1 + np.abs(rho).max())


def test_fast_icat_keeps_the_reference_errors():
    J = np.eye(2)
    levels = [[hqp.Equality(J, [1.0, 0.0]), hqp.Equality(J, [0.0, 1.0], icat=(1e-3, 1e-2, 1.0))]]
    with pytest.raises(hqp.ConfigurationError):
        FastICAT().solve(levels)
    with pytest.raises(hqp.ConfigurationError):
        FastICAT().solve([])


# -- the exact rearrangements of the kernel (hqp/_icat_kernel.py, docs/performance.md) ----------


def psd_with_spectrum(rng, eigenvalues):
    """A symmetric matrix with the given eigenvalues and random eigenvectors."""
    V, _ = np.linalg.qr(rng.normal(size=(len(eigenvalues), len(eigenvalues))))
    return (V * np.asarray(eigenvalues)) @ V.T


@pytest.mark.parametrize(
    "spectrum",
    (
        "all above thr",  # the Cholesky solve
        "some inside (0, thr)",  # eigh: regularised eigenvalues
        "singular",  # eigh: zero eigenvalues (R in the range of S, as iCAT's XᵀA² is)
        "one row",  # 1×1
    ),
)
def test_kernel_regularised_inverse_is_the_reference_one(spectrum):
    from hqp import _icat_kernel as K

    rng = np.random.default_rng(7)
    lam, thr = 1e-4, 1e-2
    ev = {
        "all above thr": rng.uniform(thr, 5.0, 9),
        "some inside (0, thr)": np.r_[rng.uniform(0, thr, 4), rng.uniform(thr, 5.0, 5)],
        "singular": np.r_[np.zeros(4), rng.uniform(1e-3, 5.0, 5)],
        "one row": [3e-3],
    }[spectrum]
    S = psd_with_spectrum(rng, ev)
    R = rng.normal(size=(S.shape[0], 3))
    if spectrum == "singular":  # dRegPinv/dλ is 1/λ_reg at 0: only the range of S is well posed
        B = rng.normal(size=(5, 9))
        S, R = B.T @ B, B.T @ rng.normal(size=(5, 3))
    expected = hqp.reg_pinv(S, lam, thr) @ R
    got = K.reg_pinv_apply(S, R, lam, thr)
    assert np.abs(got - expected).max() <= ICAT_FAST_TOL * (1 + np.abs(expected).max())


def test_kernel_cholesky_path_requires_every_eigenvalue_above_thr():
    """The regulariser is zero only at or above ``thr``: one eigenvalue just below it must send
    the matrix to the eigendecomposition (the plain inverse would be off by ``p/λ``)."""
    from hqp import _icat_kernel as K

    thr = 1e-2
    S = np.diag([0.9 * thr, 1.0, 2.0])
    L = np.empty((3, 3))
    assert not K.cholesky(S, thr, L)
    assert K.cholesky(np.diag([1.1 * thr, 1.0, 2.0]), thr, L)
    got = K.reg_pinv_apply(S, np.eye(3), 1e-4, thr)
    np.testing.assert_allclose(got, hqp.reg_pinv(S, 1e-4, thr), rtol=0, atol=1e-12)
    assert abs(got[0, 0] - 1 / (0.9 * thr)) > 1e-3  # the plain inverse differs


@pytest.mark.parametrize("m", (1, 3, 6))
def test_gram_form_of_p2_is_the_reference_icat_pinv(m):
    """``RegPinv(XᵀAX)·XᵀA² = Bᵀ·RegPinv(BBᵀ)·A^{3/2}`` with ``B = A^½X`` (m < n rows, some
    of them weakly active, some directions regularised).

    RegPinv's slope is up to 1/λ = 1e4 inside the band, so an eigenvalue's round-off
    ``ε‖BBᵀ‖`` moves the answer by up to ``1e4·ε‖BBᵀ‖`` in any correct method: the rows are
    scaled so that ``‖BBᵀ‖ ≤ trace ≲ 1`` keeps that bound near ``ICAT_FAST_TOL``."""
    from hqp import _icat_kernel as K

    rng = np.random.default_rng(m)
    n = 13
    J = rng.normal(size=(m, n)) * np.r_[0.2, 0.05, 0.01, 0.1, 0.1, 0.1][:m, None]
    a = rng.uniform(0.01, 1.0, m)
    xdot, rho = rng.normal(size=m), np.zeros(n)
    Q_got, rho_got = K.task(a, J, np.eye(n), rho, xdot, 1e-4, 1e-2, 10.0, True)
    Q_ref, rho_ref = hqp.icat_task(a, J, np.eye(n), rho, xdot, 1e-4, 1e-2, 10.0)
    P2 = hqp.icat_pinv(J, a, np.eye(n), 1e-4, 1e-2, 10.0)
    np.testing.assert_allclose(Q_got, np.eye(n) - P2 @ J, rtol=0, atol=ICAT_FAST_TOL)
    np.testing.assert_allclose(Q_got, Q_ref, rtol=0, atol=ICAT_FAST_TOL)
    scale = 1.0 + np.abs(rho_ref).max()  # the criterion of assert_same_step
    np.testing.assert_allclose(rho_got, rho_ref, rtol=0, atol=ICAT_FAST_TOL * scale)


def test_fully_inactive_levels_leave_the_reference_step_unchanged():
    """A level whose activations are all zero is skipped by the kernel; the reference runs it
    and must land on the same step (its pseudo-inverse is multiplied by ``A = 0``)."""
    rng = np.random.default_rng(11)
    levels = with_activations(uvms_like_stack(11), rng)
    for k in (0, 3, 5):
        (t,) = levels[k]
        off = np.zeros(t.m)
        if isinstance(t, hqp.Equality):
            levels[k] = [hqp.Equality(t.J, t.target, activation=off)]
        else:
            levels[k] = [hqp.Inequality(t.J, t.lower, t.upper, activation=off)]
    assert_same_step(levels)
    kept = [lvl for k, lvl in enumerate(levels) if k not in (0, 3, 5)]
    np.testing.assert_allclose(
        hqp.ICAT().solve(levels).x, hqp.ICAT().solve(kept).x, rtol=0, atol=1e-15
    )


def test_kernel_leaves_negative_activations_to_the_reference():
    from hqp import _icat_kernel as K

    n = 3
    J = np.eye(n)
    rows = np.r_[[-0.5, 1.0, 1.0], np.ones(n), np.zeros(n), np.zeros(n)]
    _, rho, _, ok = K.solve(
        J, rows, np.array([0, 3]), np.array([[1e-4, 1e-2, 10.0]]), np.array([1e-4, 1e-2, 10.0])
    )
    assert not ok and np.isnan(rho).all()


@pytest.mark.parametrize("n", (2, 6, 7, 13))
def test_kernel_eigendecomposition_reconstructs_symmetric_matrices(n):
    """The kernel's Householder + QL eigensolver against LAPACK's eigenvalues, and its
    eigenvectors orthonormal and reconstructing the matrix (full rank, low rank, diagonal with
    repeated entries, zero)."""
    from hqp import _icat_kernel as K

    rng = np.random.default_rng(n)
    for trial in range(60):
        r = int(rng.integers(1, n + 1))
        B = rng.normal(size=(r, n)) * 10.0 ** rng.uniform(-4, 1, size=(r, 1))
        S = {0: B.T @ B, 1: np.diag(rng.choice([0.0, 0.5, 2.0], n)), 2: np.zeros((n, n))}[trial % 3]
        ev, V = K.symmetric_eigen(S)
        scale = max(np.abs(S).max(), 1.0)
        assert np.abs(np.sort(ev) - np.linalg.eigvalsh(S)).max() <= 1e-14 * scale
        assert np.abs(V.T @ V - np.eye(n)).max() <= 1e-14
        assert np.abs((V * ev) @ V.T - S).max() <= 1e-14 * scale


def test_fast_icat_answers_q10_small_transition_and_manipulation_like_the_reference():
    """The mission's own stacks: the phased transition into manipulation at ~16 s (two actions'
    tasks, bell-blended activations, partly active levels) and manipulation after it, with the
    coordination solve — every step answered by the kernel, sampled steps equal to the
    reference."""
    from hqp.scenarios import spec
    from hqp.scenarios.simulator import Simulation

    scenario = spec.load("q10-small")
    solver, sampled, steps = FastICAT(), [], [0]
    solve = solver.solve

    def recording(levels):
        sol = solve(levels)
        if steps[0] * scenario.dt >= 15.8 and steps[0] % 8 == 0:
            sampled.append((levels, sol))
        return sol

    solver.solve = recording
    traj = Simulation(scenario, solver).run(
        18.0, progress=lambda k: steps.__setitem__(0, steps[0] + k)
    )
    assert solver.fallbacks == 0
    assert np.ptp(np.asarray(traj.columns["action"])) > 0  # the transition is in the window
    partly_active = 0
    for levels, got in sampled:
        ref = hqp.ICAT().solve(levels)
        assert np.abs(got.x - ref.x).max() <= ICAT_FAST_TOL * (1 + np.abs(ref.x).max())
        a = np.concatenate([t.activation for lvl in levels for t in lvl])
        partly_active += bool(((a > 0) & (a < 1)).any())
    assert len(sampled) > 100 and partly_active > 0
