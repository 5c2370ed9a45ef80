"""Orientation errors of the course code (docs/icat.md): versor lemma, Cartesian error,
saturation."""

from __future__ import annotations

import math

import numpy as np

#: Below this ``‖σ/2‖`` the versor lemma treats the rotations as parallel or antiparallel.
VERSOR_LEMMA_SIN_EPS = 1e-6
#: Below this ``‖a×b‖`` the reduced versor lemma returns zero.
REDUCED_VERSOR_LEMMA_EPS = 1e-11


def saturate(x, m: float) -> np.ndarray:
    """Scale the whole vector ``x`` by ``m / max|xᵢ|`` when that maximum exceeds ``m``."""
    x = np.asarray(x, dtype=float)
    peak = np.max(np.abs(x)) if x.size else 0.0
    return x * (m / peak) if peak > m else x.copy()


def versor_lemma(R1, R2) -> np.ndarray:
    """Misalignment vector ρ (rad, axis·angle) between the frames of ``R1`` and ``R2``.

    ``σ = i1×i2 + j1×j2 + k1×k2`` (columns), ``s = ‖σ/2‖``, ``c = (tr(R1ᵀR2) − 1)/2``.
    """
    R1 = np.asarray(R1, dtype=float)
    R2 = np.asarray(R2, dtype=float)
    # σ = Σ_i R1[:, i] × R2[:, i], written with row dot products (np.cross is slow on 3-vectors)
    sigma = np.array(
        [
            R1[1] @ R2[2] - R1[2] @ R2[1],
            R1[2] @ R2[0] - R1[0] @ R2[2],
            R1[0] @ R2[1] - R1[1] @ R2[0],
        ]
    )
    s = np.linalg.norm(sigma / 2.0)
    c = (np.sum(R1 * R2) - 1.0) / 2.0
    if s > VERSOR_LEMMA_SIN_EPS:
        return (sigma / 2.0) * np.arctan2(s, c) / s
    if c > 0:
        return np.zeros(3)
    # 180°: the axis is the largest column of R1 + R2, scaled to norm π.
    M = R1 + R2
    col = M[:, int(np.argmax(np.linalg.norm(M, axis=0)))]
    return col / np.linalg.norm(col) * np.pi


def cart_error(T1, T2) -> tuple[np.ndarray, np.ndarray]:
    """Cartesian error of the course code: ``(ang, lin) = (−VersorLemma(R1, R2), p1 − p2)``."""
    T1 = np.asarray(T1, dtype=float)
    T2 = np.asarray(T2, dtype=float)
    return -versor_lemma(T1[:3, :3], T2[:3, :3]), T1[:3, 3] - T2[:3, 3]


def cross(a, b) -> np.ndarray:
    """``a × b`` for 3-vectors (np.cross costs ~10 µs of overhead on this size)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def reduced_versor_lemma(a, b) -> np.ndarray:
    """Rotation vector taking unit vector ``a`` onto ``b``: ``(a×b)·θ/sinθ``, ``θ = ∠(a, b)``."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    axb = cross(a, b)
    s = math.sqrt(axb @ axb)
    if s <= REDUCED_VERSOR_LEMMA_EPS:
        return np.zeros(3)
    theta = np.arctan2(s, float(a @ b))
    return axb * theta / np.sin(theta)
