"""Small rigid-body helpers shared by the robot modules (notation of docs/conventions.md).

``rot(a, b, c) = Rz(c)·Ry(b)·Rx(a)`` (roll, pitch, yaw, rad) — exactly ``pin.rpy.rpyToMatrix``
and the URDF ``rpy`` convention. Homogeneous matrices are 4×4 ``[[R, p], [0, 1]]`` (p in m).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def rot(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``Rz(yaw)·Ry(pitch)·Rx(roll)`` (3×3)."""
    return pin.rpy.rpyToMatrix(float(roll), float(pitch), float(yaw))


def matrix_to_rpy(R: np.ndarray) -> np.ndarray:
    """Inverse of :func:`rot`: ``[roll, pitch, yaw]`` with pitch in ``[−π/2, π/2]``."""
    return np.asarray(pin.rpy.matrixToRpy(np.asarray(R, dtype=float)), dtype=float)


def homogeneous(R: np.ndarray, p) -> np.ndarray:
    """``[[R, p], [0, 1]]`` (4×4) from a rotation (3×3) and a translation (3,)."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def pose_from_eta(eta) -> np.ndarray:
    """``wTv`` (4×4) of a vehicle pose ``η = [x, y, z, roll, pitch, yaw]``."""
    return homogeneous(rot(eta[3], eta[4], eta[5]), eta[:3])


def inverse(T: np.ndarray) -> np.ndarray:
    """Inverse of a homogeneous matrix, ``[[Rᵀ, −Rᵀp], [0, 1]]``."""
    Ti = np.eye(4)
    Ti[:3, :3] = T[:3, :3].T
    Ti[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return Ti


def skew(v) -> np.ndarray:
    """Cross-product matrix: ``skew(v) @ u == v × u``."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
