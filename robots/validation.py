"""Input checks shared by the robot modules: shapes and finiteness, raising :mod:`hqp.errors`."""

from __future__ import annotations

import numpy as np

from hqp.validation import real_array

from .errors import ConfigurationError, NonFiniteError, ShapeError


def vector(name: str, value, n: int) -> np.ndarray:
    """``value`` as a fresh float array of shape ``(n,)``; ShapeError / NonFiniteError otherwise."""
    v = real_array(name, value)  # a copy: callers may keep mutating their buffer
    if v.shape != (n,):
        raise ShapeError(f"{name} must have shape ({n},), got {v.shape}")
    if not np.isfinite(v).all():
        raise NonFiniteError(f"{name} contains NaN or Inf at {np.flatnonzero(~np.isfinite(v))}")
    return v


def matrix(name: str, value, shape: tuple[int, int]) -> np.ndarray:
    """``value`` as a fresh finite float array of the given shape."""
    M = real_array(name, value)
    if M.shape != shape:
        raise ShapeError(f"{name} must have shape {shape}, got {M.shape}")
    if not np.isfinite(M).all():
        raise NonFiniteError(f"{name} contains NaN or Inf")
    return M


def scalar(name: str, value, *, positive: bool = False) -> float:
    """``value`` as a finite float; ConfigurationError if ``positive`` and ``value ≤ 0``."""
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name} must be a real number, got {value!r}") from exc
    if not np.isfinite(x):
        raise NonFiniteError(f"{name} must be finite, got {x}")
    if positive and x <= 0.0:
        raise ConfigurationError(f"{name} must be > 0, got {x}")
    return x


def homogeneous_matrix(name: str, value) -> np.ndarray:
    """A finite 4×4 rigid transform (rotation orthonormal to 1e-6, last row [0 0 0 1]);
    ConfigurationError if it is not one."""
    T = matrix(name, value, (4, 4))
    R = T[:3, :3]
    if (
        np.abs(R.T @ R - np.eye(3)).max() > 1e-6
        or np.linalg.det(R) < 0
        or np.abs(T[3] - [0, 0, 0, 1]).max() > 0
    ):
        raise ConfigurationError(f"{name} is not a rigid transform [[R, p], [0, 0, 0, 1]]")
    return T
