"""Kinematic quantities of one UVMS state, in the control order of docs/conventions.md.

Every Jacobian here acts on ``ẏ = [q̇ (n_arm); v (3, in <v>); ω (3, in <v>)]`` and is
``m × nv`` with ``nv = n_arm + 6``. Angular rows come first wherever a 6-row Jacobian mixes
both (``bJe``, the tool Jacobian), as in the course code.

A :class:`Kinematics` object is produced by :meth:`robots.UVMSModel.kinematics`, which runs one
Pinocchio pass (joint Jacobians + frame placements) and copies out the tool pose and the
flange/tool Jacobians. Everything else is derived lazily on first access and cached on the object
(:class:`lazy`, a lock-free ``functools.cached_property``): the control loop pays only for what
its tasks read. The manipulability gradient is in closed form from ``bJe``
(:func:`manipulability_gradient`), no second Pinocchio pass; Pinocchio's kinematic Hessian
(``dbJe_dq``) stays available as its reference (it reruns Pinocchio from the configuration stored
on the object, so it stays correct even if the model has computed other states since). Away from
singularities μ and its gradient come from one compiled call
(:mod:`robots._manipulability_kernel`), the numpy/LAPACK code here being its readable reference
and its fallback.

Internally Pinocchio is evaluated with the free flyer at the identity, i.e. Pinocchio's world is
``<v>``: every arm quantity the tasks need is relative to the vehicle, and this keeps the
numbers free of the round-off of world coordinates ~40 m from the origin. World poses are
composed with ``wTv`` afterwards.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Generic, Protocol, TypeVar, overload

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from hqp.icat import reg_pinv

T = TypeVar("T")


class lazy(Generic[T]):
    """A property computed on first access and stored in the instance's ``__dict__`` (which then
    shadows it): ``functools.cached_property`` without the per-access lock it takes on Python
    < 3.12 (~1 µs per first access, several per control step)."""

    def __init__(self, func: Callable[..., T]) -> None:
        self.func = func
        self.name = func.__name__
        self.__doc__ = func.__doc__

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    @overload
    def __get__(self, obj: None, owner: type | None = None) -> lazy[T]: ...
    @overload
    def __get__(self, obj: object, owner: type | None = None) -> T: ...
    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        value = obj.__dict__[self.name] = self.func(obj)
        return value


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
    _tTe: np.ndarray
    _tool_rows_cols: tuple

    def _flange_jacobian_derivatives(self, q_pin: np.ndarray) -> np.ndarray: ...
    def pinocchio_vehicle_frame_configuration(self, q: np.ndarray) -> np.ndarray: ...


#: Pinocchio's 6-row Jacobians are [linear; angular]; ours are [angular; linear].
ANGULAR_FIRST = np.array([3, 4, 5, 0, 1, 2])

#: ``rot`` (:mod:`.transforms`) of a 3-vector ``[roll, pitch, yaw]``: Pinocchio's overload taking
#: the vector calls the three-angle one, so it is the same matrix without three ``float`` calls.
_rpy_to_matrix = pin.rpy.rpyToMatrix

#: Flat (C-order) indices of the reorderings of a 6 × nv Pinocchio Jacobian, per (shape, key):
#: one ``ndarray.take`` gathers what a fancy index (``J[rows][:, cols]``, ``np.ix_``) gathers, in
#: a fifth of the time (~0.6 against ~3.5 µs), the same numbers (a gather does no arithmetic).
_GATHERS: dict[tuple, np.ndarray] = {}


def _gather(J: np.ndarray, key: str, index) -> np.ndarray:
    """``J[index]`` by :meth:`numpy.ndarray.take` of cached flat indices (``key`` names
    ``index``, which must not change for a given ``J.shape``)."""
    flat = _GATHERS.get((J.shape, key))
    if flat is None:
        flat = _GATHERS[J.shape, key] = np.arange(J.size).reshape(J.shape)[index]
    return J.take(flat)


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


#: Index rotations of a cross product: (a × b)_i = a_{i+1} b_{i+2} − a_{i+2} b_{i+1}.
_NEXT, _PREV = np.array([1, 2, 0]), np.array([2, 0, 1])


def _cross_columns(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Column-wise cross products ``a[:, j] × b[:, j]`` of two 3 × n arrays."""
    return a[_NEXT] * b[_PREV] - a[_PREV] * b[_NEXT]


def manipulability_gradient(Je: np.ndarray, X: np.ndarray, mu: float) -> np.ndarray:
    """``Jμ_k = μ·tr(∂Je/∂q_k · Xᵀ)`` (n,) in closed form, ``X`` (6 × n) standing for ``(Je⁺)ᵀ``.

    ``Je = [ω-rows; v-rows]`` is a geometric Jacobian of a chain (columns ``[z_j; v_j]``, ``z_j``
    the joint axis, ``v_j = z_j × (p_e − p_j)``, one fixed frame). Joint ``k`` turns everything
    after it about ``z_k``, so for ``j ≥ k``: ``∂z_j/∂q_k = z_k × z_j``, ``∂v_j/∂q_k = z_k × v_j``
    (Jacobi identity), and for ``j < k`` only the end point moves: ``∂v_j/∂q_k = z_j × v_k``,
    ``∂z_j/∂q_k = 0`` (the kinematic Hessian of a serial chain). With ``x_j = [xω_j; xv_j]`` the
    columns of ``X`` and the triple product ``(a × b)·c = a·(b × c)``, the trace sums to

        ``Jμ_k / μ = z_k · Σ_{j ≥ k} (z_j × xω_j + v_j × xv_j) + v_k · Σ_{j < k} (xv_j × z_j)``,

    two running sums instead of the n × 6 × n Hessian. A prismatic joint (``z_j = 0``,
    ``v_j`` its axis) fits the same formula; a joint off the flange's chain has a zero column and
    contributes nothing (columns on the chain are in parent-before-child order, as Pinocchio
    numbers joints). Checked against Pinocchio's Hessian and finite differences
    (tests/test_fast_kinematics.py).
    """
    Z, V, Xw, Xv = Je[:3], Je[3:], X[:3], X[3:]
    c = _cross_columns(Z, Xw) + _cross_columns(V, Xv)
    d = _cross_columns(Xv, Z)
    after = c[:, ::-1].cumsum(axis=1)[:, ::-1]  # Σ_{j ≥ k} c_j
    before = d.cumsum(axis=1) - d  # Σ_{j < k} d_j
    return mu * ((Z * after).sum(axis=0) + (V * before).sum(axis=0))


_COMPILED: list[Callable] = []


def _compiled() -> Callable:
    """The compiled manipulability (imported on first use: numba compiles or loads its cache
    then, not when the robots package is imported)."""
    if not _COMPILED:
        from ._manipulability_kernel import flange_manipulability

        _COMPILED.append(flange_manipulability)
    return _COMPILED[0]


class Kinematics:
    """Poses and task Jacobians of a UVMS at ``(η, q)``; see the module docstring.

    Eager (numpy arrays): ``eta`` (6,), ``q`` (n_arm,), ``vTt`` (4×4, m).
    Lazy, cached: ``vTe``, ``wRv``, ``wTv``, ``vTb``, ``bTe``, ``wTt``, ``bJe``, ``dbJe_dq``,
    ``tool_jacobian``, ``vehicle_linear_jacobian``, ``vehicle_angular_jacobian``,
    ``altitude_jacobian``, ``manipulability``, ``manipulability_jacobian``.
    """

    def __init__(
        self,
        model: KinematicModel,
        eta: np.ndarray,
        q: np.ndarray,
        vTt: np.ndarray,
        flange_jacobian: np.ndarray,
        tool_jacobian_pin: np.ndarray,
    ) -> None:
        self.eta = eta
        self.q = q
        self.vTt = vTt
        self._model = model
        # Pinocchio frame Jacobians, LOCAL_WORLD_ALIGNED in <v>: rows [v; ω], cols [ff(6); q̇]
        self._J_flange = flange_jacobian
        self._J_tool = tool_jacobian_pin

    # ---- poses --------------------------------------------------------------------------

    @lazy
    def vTe(self) -> np.ndarray:
        """Flange in the vehicle (4×4): ``vTt · tTe`` (the tool is rigid on the flange)."""
        return self.vTt @ self._model._tTe

    @lazy
    def wRv(self) -> np.ndarray:
        """Vehicle attitude ``rot(roll, pitch, yaw)`` (3×3)."""
        return _rpy_to_matrix(self.eta[3:])

    @lazy
    def wTv(self) -> np.ndarray:
        """Vehicle pose in the world (4×4), ``[[wRv, ʷp_v], [0, 1]]``."""
        T = np.zeros((4, 4))  # (not transforms.homogeneous: np.eye costs more than the rest)
        T[:3, :3] = self.wRv
        T[:3, 3] = self.eta[:3]
        T[3, 3] = 1.0
        return T

    @lazy
    def vTb(self) -> np.ndarray:
        """Arm base in the vehicle (4×4, constant)."""
        return self._model.vTb.copy()

    @lazy
    def bTe(self) -> np.ndarray:
        """Flange in the arm base (4×4)."""
        return self._model._bTv @ self.vTe

    @lazy
    def wTt(self) -> np.ndarray:
        """Tool in the world (4×4)."""
        return self.wTv @ self.vTt

    # ---- arm Jacobians ------------------------------------------------------------------

    @lazy
    def bJe(self) -> np.ndarray:
        """Geometric Jacobian of the flange origin in ``<b>`` (6 × n_arm), rows ``[ω; v]``.

        ``bJe = diag(bRv, bRv) · (flange Jacobian in <v>, arm columns, angular rows first)``;
        the base is rigid on the vehicle, so the point velocity is the same in both frames.
        """
        # (np.dot: the same BLAS dgemm as ``@``, bit for bit, with less call overhead)
        return np.dot(
            self._model._bRv6, _gather(self._J_flange, "bJe", (ANGULAR_FIRST, slice(6, None)))
        )

    @lazy
    def dbJe_dq(self) -> np.ndarray:
        """``[k] = ∂bJe/∂q_k`` (n_arm × 6 × n_arm), from Pinocchio's kinematic Hessian (a second
        Pinocchio pass: the reference of :func:`manipulability_gradient`)."""
        model = self._model
        return model._flange_jacobian_derivatives(
            model.pinocchio_vehicle_frame_configuration(self.q)
        )

    @lazy
    def _gram_cholesky(self) -> tuple[np.ndarray, bool]:
        """``(L, ok)``: the Cholesky factor of ``G = bJe bJeᵀ`` (LAPACK ``dpotrf``, lower) and
        whether ``G`` is numerically positive definite (a rank-deficient ``bJe`` is not)."""
        J = self.bJe
        L, info = lapack.dpotrf(J @ J.T, lower=1)
        return L, info == 0 and J.shape[0] <= J.shape[1]

    @lazy
    def _compiled_manipulability(self) -> tuple[float, np.ndarray] | None:
        """``(μ, [Jμ, 0₁ₓ₆])`` (the 1 × nv row of :attr:`manipulability_jacobian`) from
        :func:`robots._manipulability_kernel.flange_manipulability` (``bJe`` formed inside the
        call, from Pinocchio's flange Jacobian), or None where it declines (not positive
        definite, or a singular value near the damping of :func:`regularized_pinv`): then the
        readable path below answers."""
        n = self._model.n_arm
        row = np.zeros((1, n + 6))  # [Jμ, 0₁ₓ₆]: the kernel writes Jμ straight into the row
        mu, ok = _compiled()(self._J_flange, self._model._bRv6, NORMAL_EQUATIONS_MIN_SV, row[0, :n])
        return (mu, row) if ok else None

    @lazy
    def manipulability(self) -> float:
        """``μ = √det(bJe bJeᵀ)`` (m³/rad³-ish mixed units, as in the course code); compiled
        (:attr:`_compiled_manipulability`) or :meth:`_manipulability_reference`."""
        compiled = self._compiled_manipulability
        return compiled[0] if compiled is not None else self._manipulability_reference()

    def _manipulability_reference(self) -> float:
        """μ as ``Π L_ii`` of the Cholesky factor, ``det`` by LU where ``G`` is not positive
        definite (the readable path)."""
        L, ok = self._gram_cholesky
        if ok:
            return math.prod(L.diagonal().tolist())
        J = self.bJe
        return math.sqrt(max(float(np.linalg.det(J @ J.T)), 0.0))

    @lazy
    def manipulability_jacobian(self) -> np.ndarray:
        """``[Jμ, 0₁ₓ₆]`` (1 × nv), ``Jμ_k = μ·tr(∂bJe/∂q_k · bJe⁺)`` (docs/tasks.md).

        ``bJe⁺`` is :func:`regularized_pinv` (λ = thr = 1e-4); with the exact pseudo-inverse this
        is the exact gradient of μ, since ``∂ log det(JJᵀ) = 2 tr(∂J · J⁺)``. The trace is summed
        in closed form: compiled (:attr:`_compiled_manipulability`) or by
        :meth:`manipulability_jacobian_reference`.
        """
        compiled = self._compiled_manipulability
        if compiled is None:
            return self.manipulability_jacobian_reference()
        return compiled[1]

    def manipulability_jacobian_reference(self) -> np.ndarray:
        """:attr:`manipulability_jacobian` by the readable numpy/LAPACK path
        (:func:`manipulability_gradient` on :meth:`_manipulability_pinv_t`)."""
        n = self._model.n_arm
        J = np.zeros((1, n + 6))
        J[0, :n] = manipulability_gradient(
            self.bJe, self._manipulability_pinv_t(), self._manipulability_reference()
        )
        return J

    def _manipulability_pinv_t(self) -> np.ndarray:
        """``(bJe⁺)ᵀ`` (m × n) as :func:`regularized_pinv` gives it, without an SVD away from
        singularities.

        With ``G = bJe bJeᵀ`` (m × m) and ``μ² = det G = Π σ_i²``, the arithmetic–geometric mean
        inequality bounds the other singular values, ``Π_{i≠min} σ_i² ≤ (tr G/(m−1))^(m−1)``, so
        ``σ_min ≥ μ / (tr G/(m−1))^((m−1)/2)``. Above :data:`NORMAL_EQUATIONS_MIN_SV` no singular
        value is damped (the threshold is far below) and ``κ(G) ≤ ~4e6`` keeps the normal
        equations ``(bJe⁺)ᵀ = G⁻¹ bJe`` (the Cholesky factor of :attr:`manipulability`, LAPACK
        ``dpotrs``) within ~1e-10 of the SVD's answer (typically 1e-14). Below it: the SVD of
        :func:`regularized_pinv`.
        """
        Je = self.bJe
        m = Je.shape[0]
        L, ok = self._gram_cholesky
        if ok and m > 1:
            mean = float(np.einsum("ij,ij->", Je, Je)) / (m - 1)  # tr G = ‖bJe‖_F²
            if self._manipulability_reference() > NORMAL_EQUATIONS_MIN_SV * mean ** ((m - 1) / 2):
                X, info = lapack.dpotrs(L, Je, lower=1)
                if info == 0:
                    return X
        return regularized_pinv(Je).T

    # ---- task Jacobians (m × nv, control order) -------------------------------------------

    @lazy
    def tool_jacobian(self) -> np.ndarray:
        """Tool twist ``[ω_t; v_t]`` expressed in ``<v>`` (6 × nv).

        Arm part ``S_te·diag(vRb, vRb)·bJe``, vehicle part ``[[0, I], [I, −skew(ᵛp_t)]]``
        (docs/tasks.md); both come straight from Pinocchio's tool-frame Jacobian, reordered.
        """
        return _gather(self._J_tool, "tool", self._model._tool_rows_cols)

    @lazy
    def vehicle_linear_jacobian(self) -> np.ndarray:
        """World linear velocity of the vehicle origin, ``[0₃ₓₙ, wRv, 0₃]`` (3 × nv)."""
        n = self._model.n_arm
        J = np.zeros((3, n + 6))
        J[:, n : n + 3] = self.wRv
        return J

    @lazy
    def vehicle_angular_jacobian(self) -> np.ndarray:
        """World angular velocity of the vehicle, ``[0₃ₓₙ, 0₃, wRv]`` (3 × nv)."""
        n = self._model.n_arm
        J = np.zeros((3, n + 6))
        J[:, n + 3 :] = self.wRv
        return J

    @lazy
    def altitude_jacobian(self) -> np.ndarray:
        """World-z velocity of the vehicle origin, ``[0₁ₓₙ, e_zᵀ wRv, 0₁ₓ₃]`` (1 × nv)."""
        n = self._model.n_arm
        J = np.zeros((1, n + 6))
        J[0, n : n + 3] = self.wRv[2]
        return J

    def __repr__(self) -> str:
        return f"Kinematics({self._model.name}, eta={self.eta.tolist()}, q={self.q.tolist()})"
