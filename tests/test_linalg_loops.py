"""The compiled pivoted QR (``hqp._linalg.pivoted_qr``: four columns per pass over the rows, the
columns an identity leaves at zero skipped) performs the textbook loops' operations
(``pivoted_qr_readable``, one column at a time): the same ``Q``, ``R``, pivots and rank, bit for
bit — signed zeros included — so every kernel answer is unchanged (docs/performance.md, issue
9k)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from hqp._linalg import pivoted_qr, pivoted_qr_readable  # noqa: E402


def _bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


def _same(a, b) -> bool:
    return (
        a[3] == b[3]
        and np.array_equal(a[2], b[2])
        and all(x.shape == y.shape and np.array_equal(_bits(x), _bits(y)) for x, y in
                ((a[0], b[0]), (a[1], b[1])))
    )  # fmt: skip


def _matrices(seed: int, count: int):
    rng = np.random.default_rng(seed)
    for trial in range(count):
        m, p = (int(v) for v in rng.integers(1, 16, size=2))
        if trial % 4 == 0:  # the kernel's shapes: 13 variables by a level's rows
            m, p = 13, int(rng.integers(1, 8))
        A = rng.standard_normal((m, p)) * 10.0 ** float(rng.integers(-8, 8))
        if trial % 3 == 0 and p > 1:  # rank deficient
            A[:, -1] = 2.0 * A[:, 0]
        if trial % 5 == 0:
            A[:, int(rng.integers(0, p))] = 0.0
        if trial % 7 == 0:
            A[rng.random(A.shape) < 0.5] = -0.0
        yield A


def test_compiled_pivoted_qr_is_the_readable_loops_bit_for_bit():
    for A in _matrices(2026, 1500):
        assert _same(pivoted_qr(A, 1e-9), pivoted_qr_readable(A, 1e-9)), A.shape
    # rank decisions at the tolerance: rows of an exactly singular block
    B = np.vstack([np.eye(13)[:, :6], np.eye(13)[:, :6]])[:13]
    assert _same(pivoted_qr(B, 1e-9), pivoted_qr_readable(B, 1e-9))


def test_bit_comparison_catches_a_1e12_error():
    """The criterion can fail: the largest entry moved by 1e-12 relative changes some bit of
    the answer, in every case."""
    count = 0
    for A in _matrices(7, 200):
        if not np.any(A):
            continue
        B = A.copy()
        i = np.unravel_index(np.argmax(np.abs(B)), B.shape)
        B[i] *= 1.0 + 1e-12
        assert not _same(pivoted_qr(B, 1e-9), pivoted_qr_readable(A, 1e-9)), A.shape
        count += 1
    assert count > 150


def _rows_times_readable(J, rows, Z):
    out = np.zeros((rows.size, Z.shape[1]))
    for a, i in enumerate(rows):
        for c in range(Z.shape[1]):
            s = 0.0
            for t in range(J.shape[1]):
                s += J[i, t] * Z[t, c]
            out[a, c] = s
    return out


def _householder_readable(Lm, V, bt):
    m, k = Lm.shape
    for j in range(k):
        bt[j] = 0.0
        nrm = np.sqrt(sum(Lm[i, j] * Lm[i, j] for i in range(j, m)))
        if nrm == 0.0:
            continue
        alpha = -nrm if Lm[j, j] >= 0.0 else nrm
        V[j:m, j] = Lm[j:m, j]
        V[j, j] -= alpha
        vn2 = 0.0
        for i in range(j, m):
            vn2 += V[i, j] * V[i, j]
        if vn2 == 0.0:
            continue
        b = bt[j] = 2.0 / vn2
        for col in range(j, k):
            d = 0.0
            for i in range(j, m):
                d += V[i, j] * Lm[i, col]
            d *= b
            for i in range(j, m):
                Lm[i, col] -= d * V[i, j]


def test_compiled_row_products_and_householder_are_the_readable_loops_bit_for_bit():
    """``_active_set._rows_times`` (``J[rows] Z``) and ``_closed_form._householder`` (the damped
    least squares' factor), four columns per pass, against the one-column loops."""
    from hqp._active_set import _rows_times
    from hqp._closed_form import _householder

    rng = np.random.default_rng(99)
    for trial in range(300):
        n, r, m = 13, int(rng.integers(0, 14)), int(rng.integers(1, 9))
        J = rng.standard_normal((m + 3, n))
        J[rng.random(J.shape) < 0.2] = -0.0
        Z = rng.standard_normal((n, r))
        rows = rng.permutation(m + 3)[:m]
        a, b = _rows_times(J, rows, Z), _rows_times_readable(J, rows, Z)
        assert np.array_equal(_bits(a), _bits(b))
        k = int(rng.integers(1, m + 1))
        Lm = rng.standard_normal((m + k, k))
        if trial % 4 == 0:
            Lm[:, -1] = 0.0
        L1, L2 = Lm.copy(), Lm.copy()
        V1, V2 = np.zeros((m + k + 2, k)), np.zeros((m + k + 2, k))
        b1, b2 = np.zeros(k), np.zeros(k)
        _householder(L1, V1, b1)
        _householder_readable(L2, V2, b2)
        for x, y in ((L1, L2), (V1, V2), (b1, b2)):
            assert np.array_equal(_bits(x), _bits(y))
