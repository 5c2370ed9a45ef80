"""Time integration of the UVMS state ``(η, q)`` under a command ``ẏ = [q̇; v; ω]``
(docs/conventions.md).

* ``"euler-rpy"`` (default, the course simulator): explicit Euler on
  ``q̇``, ``ṗ = wRv·v`` and ``[φ̇, θ̇, ψ̇] = E(φ, θ)·ω`` with everything evaluated *before* the
  step, where::

      E·ω = [ωx + tanθ sinφ ωy + tanθ cosφ ωz,
             cosφ ωy − sinφ ωz,
             (sinφ ωy + cosφ ωz) / cosθ]

  (φ roll, θ pitch; singular at θ = ±π/2, like the course code).
* ``"se3"``: Pinocchio's exponential map on the free flyer, ``wTv ← wTv · exp(dt·[v; ω])``
  (exact for a constant body twist), ``q ← q + q̇·dt``; η is read back with
  ``pin.rpy.matrixToRpy`` and its roll and yaw are unwrapped to stay within π of the previous
  values (so yaw does not jump by 2π where euler-rpy would grow continuously).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .transforms import matrix_to_rpy, rot

METHODS = ("euler-rpy", "se3")


def rpy_rates(rpy: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """``[φ̇, θ̇, ψ̇] = E(φ, θ)·ω`` for a body angular velocity ``ω`` (rad/s, in ``<v>``)."""
    phi, theta = rpy[0], rpy[1]
    sphi, cphi = math.sin(phi), math.cos(phi)
    tth, cth = math.tan(theta), math.cos(theta)
    wx, wy, wz = omega
    return np.array(
        [
            wx + tth * sphi * wy + tth * cphi * wz,
            cphi * wy - sphi * wz,
            (sphi * wy + cphi * wz) / cth,
        ]
    )


def euler_rpy_step(
    eta: np.ndarray, q: np.ndarray, ydot: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """One euler-rpy step (inputs already validated); returns new ``(η, q)`` arrays."""
    n = q.shape[0]
    v, w = ydot[n : n + 3], ydot[n + 3 : n + 6]
    eta_new = np.empty(6)
    eta_new[:3] = eta[:3] + rot(eta[3], eta[4], eta[5]) @ v * dt
    eta_new[3:] = eta[3:] + rpy_rates(eta[3:], w) * dt
    return eta_new, q + ydot[:n] * dt


def _unwrap_near(angle: float, reference: float) -> float:
    """``angle + 2πk`` closest to ``reference``."""
    return reference + math.remainder(angle - reference, 2.0 * math.pi)


def se3_step(
    model: pin.Model,
    q_pin: np.ndarray,
    eta: np.ndarray,
    q: np.ndarray,
    ydot: np.ndarray,
    dt: float,
) -> tuple[np.ndarray, np.ndarray]:
    """One ``pin.integrate`` step on the free-flyer model.

    ``q_pin`` is a scratch configuration buffer (nq,) that is overwritten. Pinocchio's tangent
    vector is ``[v; ω; q̇]`` (free flyer first, body frame), so ``ẏ`` is reordered here.
    """
    n = q.shape[0]
    q_pin[:3] = eta[:3]
    q_pin[3:7] = pin.Quaternion(rot(eta[3], eta[4], eta[5])).coeffs()  # (x, y, z, w)
    q_pin[7:] = q
    v_pin = np.concatenate((ydot[n:], ydot[:n])) * dt
    out = pin.integrate(model, q_pin, v_pin)
    R = pin.Quaternion(out[6], out[3], out[4], out[5]).toRotationMatrix()  # ctor takes (w, x, y, z)
    rpy = matrix_to_rpy(R)
    eta_new = np.empty(6)
    eta_new[:3] = out[:3]
    eta_new[3] = _unwrap_near(rpy[0], eta[3])
    eta_new[4] = rpy[1]
    eta_new[5] = _unwrap_near(rpy[2], eta[5])
    return eta_new, out[7:].copy()
