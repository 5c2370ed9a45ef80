"""Kinematic quantities of one UVMS state, in the control order of docs/conventions.md.

Every Jacobian here acts on ``ẏ = [q̇ (n_arm); v (3, in <v>); ω (3, in <v>)]`` and is
``m × nv`` with ``nv = n_arm + 6``. Angular rows come first wherever a 6-row Jacobian mixes
both (``bJe``, the tool Jacobian), as in the course code.

A :class:`Kinematics` object is produced by :meth:`robots.UVMSModel.kinematics`, which runs one
Pinocchio pass (joint Jacobians + frame placements) and copies out the flange/tool poses and
Jacobians. Everything else is derived lazily on first access and cached on the object
(``functools.cached_property``): the control loop pays only for what its tasks read. The
kinematic Hessian (``dbJe_dq``, ``manipulability_jacobian``) is the expensive part; it reruns
Pinocchio from the configuration stored on the object, so it stays correct even if the model has
computed other states since.

Internally Pinocchio is evaluated with the free flyer at the identity, i.e. Pinocchio's world is
``<v>``: every arm quantity the tasks need is relative to the vehicle, and this keeps the
numbers free of the round-off of world coordinates ~40 m from the origin. World poses are
composed with ``wTv`` afterwards.
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import Protocol

import numpy as np

from hqp.icat import reg_pinv

from .transforms import homogeneous, rot


class KinematicModel(Protocol):
    """What :class:`Kinematics` reads from its model (:class:`robots.model.UVMSModel`).

    Declared here so that this module does not import ``robots.model`` (which imports this one):
    no import cycle, not even for type checkers.
    """

    name: str
    n_arm: int
    vTb: np.ndarray
    _bTv: np.ndarray
    _bRv6: np.ndarray
    _tool_rows_cols: tuple

    def _flange_jacobian_derivatives(self, q_pin: np.ndarray) -> np.ndarray: ...


#: Pinocchio's 6-row Jacobians are [linear; angular]; ours are [angular; linear].
ANGULAR_FIRST = np.array([3, 4, 5, 0, 1, 2])

#: λ and threshold of the SVD-regularised pseudo-inverse in the manipulability task (docs/tasks.md).
MANIPULABILITY_PINV_LAMBDA = 1e-4
MANIPULABILITY_PINV_THRESHOLD = 1e-4
#: Lower bound on σ_min(bJe) above which the manipulability gradient takes the normal equations
#: instead of an SVD (see :meth:`Kinematics._manipulability_pinv`).
NORMAL_EQUATIONS_MIN_SV = 1e-3


def regularized_pinv(
    M: np.ndarray,
    lam: float = MANIPULABILITY_PINV_LAMBDA,
    threshold: float = MANIPULABILITY_PINV_THRESHOLD,
) -> np.ndarray:
    """iCAT's SVD-regularised pseudo-inverse (:func:`hqp.reg_pinv`, docs/icat.md) with the
    manipulability task's parameters (docs/tasks.md): ``σ⁺ = σ / (σ² + Dec(0, thr, 0, λ, σ))``,
    the exact pseudo-inverse away from singularities."""
    return reg_pinv(M, lam, threshold)


class Kinematics:
    """Poses and task Jacobians of a UVMS at ``(η, q)``; see the module docstring.

    Eager (numpy arrays): ``eta`` (6,), ``q`` (n_arm,), ``vTe`` and ``vTt`` (4×4, m).
    Lazy, cached: ``wRv``, ``wTv``, ``vTb``, ``bTe``, ``wTt``, ``bJe``, ``dbJe_dq``,
    ``tool_jacobian``, ``vehicle_linear_jacobian``, ``vehicle_angular_jacobian``,
    ``altitude_jacobian``, ``manipulability``, ``manipulability_jacobian``.
    """

    def __init__(
        self,
        model: KinematicModel,
        eta: np.ndarray,
        q: np.ndarray,
        q_pin: np.ndarray,
        vTe: np.ndarray,
        vTt: np.ndarray,
        flange_jacobian: np.ndarray,
        tool_jacobian_pin: np.ndarray,
    ) -> None:
        self.eta = eta
        self.q = q
        self.vTe = vTe
        self.vTt = vTt
        self._model = model
        self._q_pin = q_pin
        # Pinocchio frame Jacobians, LOCAL_WORLD_ALIGNED in <v>: rows [v; ω], cols [ff(6); q̇]
        self._J_flange = flange_jacobian
        self._J_tool = tool_jacobian_pin

    # ---- poses --------------------------------------------------------------------------

    @cached_property
    def wRv(self) -> np.ndarray:
        """Vehicle attitude ``rot(roll, pitch, yaw)`` (3×3)."""
        return rot(self.eta[3], self.eta[4], self.eta[5])

    @cached_property
    def wTv(self) -> np.ndarray:
        """Vehicle pose in the world (4×4)."""
        return homogeneous(self.wRv, self.eta[:3])

    @cached_property
    def vTb(self) -> np.ndarray:
        """Arm base in the vehicle (4×4, constant)."""
        return self._model.vTb.copy()

    @cached_property
    def bTe(self) -> np.ndarray:
        """Flange in the arm base (4×4)."""
        return self._model._bTv @ self.vTe

    @cached_property
    def wTt(self) -> np.ndarray:
        """Tool in the world (4×4)."""
        return self.wTv @ self.vTt

    # ---- arm Jacobians ------------------------------------------------------------------

    @cached_property
    def bJe(self) -> np.ndarray:
        """Geometric Jacobian of the flange origin in ``<b>`` (6 × n_arm), rows ``[ω; v]``.

        ``bJe = diag(bRv, bRv) · (flange Jacobian in <v>, arm columns, angular rows first)``;
        the base is rigid on the vehicle, so the point velocity is the same in both frames.
        """
        return self._model._bRv6 @ self._J_flange[ANGULAR_FIRST, 6:]

    @cached_property
    def dbJe_dq(self) -> np.ndarray:
        """``[k] = ∂bJe/∂q_k`` (n_arm × 6 × n_arm), from Pinocchio's kinematic Hessian."""
        return self._model._flange_jacobian_derivatives(self._q_pin)

    @cached_property
    def manipulability(self) -> float:
        """``μ = √det(bJe bJeᵀ)`` (m³/rad³-ish mixed units, as in the course code)."""
        J = self.bJe
        return math.sqrt(max(float(np.linalg.det(J @ J.T)), 0.0))

    @cached_property
    def manipulability_jacobian(self) -> np.ndarray:
        """``[Jμ, 0₁ₓ₆]`` (1 × nv), ``Jμ_k = μ·tr(∂bJe/∂q_k · bJe⁺)`` (docs/tasks.md).

        ``bJe⁺`` is :func:`regularized_pinv` (λ = thr = 1e-4); with the exact pseudo-inverse this
        is the exact gradient of μ, since ``∂ log det(JJᵀ) = 2 tr(∂J · J⁺)``.
        """
        n = self._model.n_arm
        J = np.zeros((1, n + 6))
        pinv = self._manipulability_pinv()
        # tr(A_k P) = Σ_ij A_k[i, j] P[j, i]: one matrix-vector product over flattened slices
        J[0, :n] = self.manipulability * (self.dbJe_dq.reshape(n, -1) @ pinv.T.reshape(-1))
        return J

    def _manipulability_pinv(self) -> np.ndarray:
        """``bJe⁺`` as :func:`regularized_pinv` gives it, without an SVD away from singularities.

        With ``G = bJe bJeᵀ`` (m × m) and ``μ² = det G = Π σ_i²``, the arithmetic–geometric mean
        inequality bounds the other singular values, ``Π_{i≠min} σ_i² ≤ (tr G/(m−1))^(m−1)``, so
        ``σ_min ≥ μ / (tr G/(m−1))^((m−1)/2)``. Above :data:`NORMAL_EQUATIONS_MIN_SV` no singular
        value is damped (the threshold is far below) and ``κ(G) ≤ ~4e6`` keeps the normal
        equations ``bJe⁺ = bJeᵀ G⁻¹`` (one 6 × 6 solve) within ~1e-10 of the SVD's answer
        (typically 1e-14). Below it: the SVD of :func:`regularized_pinv`.
        """
        Je = self.bJe
        m, n = Je.shape
        if 1 < m <= n:
            G = Je @ Je.T
            mean = float(np.trace(G)) / (m - 1)
            if self.manipulability > NORMAL_EQUATIONS_MIN_SV * mean ** ((m - 1) / 2):
                return np.linalg.solve(G, Je).T
        return regularized_pinv(Je)

    # ---- task Jacobians (m × nv, control order) -------------------------------------------

    @cached_property
    def tool_jacobian(self) -> np.ndarray:
        """Tool twist ``[ω_t; v_t]`` expressed in ``<v>`` (6 × nv).

        Arm part ``S_te·diag(vRb, vRb)·bJe``, vehicle part ``[[0, I], [I, −skew(ᵛp_t)]]``
        (docs/tasks.md); both come straight from Pinocchio's tool-frame Jacobian, reordered.
        """
        return self._J_tool[self._model._tool_rows_cols]

    @cached_property
    def vehicle_linear_jacobian(self) -> np.ndarray:
        """World linear velocity of the vehicle origin, ``[0₃ₓₙ, wRv, 0₃]`` (3 × nv)."""
        n = self._model.n_arm
        J = np.zeros((3, n + 6))
        J[:, n : n + 3] = self.wRv
        return J

    @cached_property
    def vehicle_angular_jacobian(self) -> np.ndarray:
        """World angular velocity of the vehicle, ``[0₃ₓₙ, 0₃, wRv]`` (3 × nv)."""
        n = self._model.n_arm
        J = np.zeros((3, n + 6))
        J[:, n + 3 :] = self.wRv
        return J

    @cached_property
    def altitude_jacobian(self) -> np.ndarray:
        """World-z velocity of the vehicle origin, ``[0₁ₓₙ, e_zᵀ wRv, 0₁ₓ₃]`` (1 × nv)."""
        n = self._model.n_arm
        J = np.zeros((1, n + 6))
        J[0, n : n + 3] = self.wRv[2]
        return J

    def __repr__(self) -> str:
        return f"Kinematics({self._model.name}, eta={self.eta.tolist()}, q={self.q.tolist()})"
