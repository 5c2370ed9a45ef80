"""Tasks looking at a target (docs/tasks.md, report Q5): alignment and horizontal distance.

Both read the horizontal vehicle→target vector ``d = P_h(p_target − p_v)`` in <w> (its z
component is zero); rows act on the vehicle velocities ``v`` and ``ω`` (in <v>).
"""

from __future__ import annotations

import math

import numpy as np

from hqp.rotations import REDUCED_VERSOR_LEMMA_EPS

from .task_base import DIRECTION_EPS, UVMSTask, banded_bound, inc01


class _TargetTask(UVMSTask):
    """Shared geometry of the tasks looking at a target: horizontal vehicle→target vector d."""

    target: np.ndarray  # world point (m), set from the parameters by UVMSTask.__init__

    def __init__(self, name, nv, **params):
        super().__init__(name, nv, **params)
        self._target_xy = (float(self.target[0]), float(self.target[1]))

    def _horizontal(self, ctx) -> tuple[float, float, float]:
        """``(d_x, d_y, ‖d‖)`` of ``d = P_h(target − p_v)`` (``d_z = 0``)."""
        tx, ty = self._target_xy
        x, y = ctx.kin.eta[:2].tolist()  # ʷp_v = η[:3] (= wTv[:3, 3]; no 4 × 4 wTv built)
        dx, dy = tx - x, ty - y
        return dx, dy, math.sqrt(dx * dx + dy * dy)


class AlignmentToTarget(_TargetTask):
    """Point x_v at the horizontal projection of the vehicle→target vector (report Q5.2).

    θ = ‖ρ‖, ρ = RVL(i_v, d̂) in <w>; θ̇ = nᵀ(ω_d − ω_v) with ω_d = d × ḋ/‖d‖², ḋ = −P_h wRv v:
    J = nᵀ [0, −[d×] P_h wRv/‖d‖², −wRv]. iCAT: ẋ = −(gain θ + bias·min(1, θ/bias_width)),
    A = Inc(θ_lo, θ_hi, 0, 1, θ). QP: θ̇ ≤ banded_bound(ẋ, A, gain(θ_hi − θ_lo)) — free below
    θ_lo, like iCAT.

    Written out for ``d_z = 0``: with ``i_v = (a_x, a_y, a_z)`` (the first column of ``wRv``) and
    ``d̂ = (b_x, b_y, 0)``, ``i_v × d̂ = (−a_z b_y, a_z b_x, a_x b_y − a_y b_x)``; and
    ``nᵀ[d×]P_h = ((n × d)_x, (n × d)_y, 0) = (−n_z d_y, n_z d_x, 0)``."""

    defaults = {
        "target": [0.0, 0.0, 0.0],
        "gain": 0.5,
        "bias": 0.0,
        "bias_width": 0.05,
        "theta_low": 0.01,
        "theta_high": 0.05,
    }

    def evaluate(self, ctx, phase=1.0):
        dx, dy, dist = self._horizontal(ctx)
        J = np.zeros((1, self.nv))
        if dist < DIRECTION_EPS:
            return self._inequality(J, None, None, 0.0, 0.0, phase), 0.0
        r0, r1, r2 = ctx.kin.wRv.tolist()  # the rows of wRv (floats: no 3-vector numpy calls)
        ax, ay, az = r0[0], r1[0], r2[0]
        bx, by = dx / dist, dy / dist
        # ρ = RVL(i_v, d̂) (hqp.rotations.reduced_versor_lemma)
        cx, cy, cz = -az * by, az * bx, ax * by - ay * bx
        s = math.sqrt(cx * cx + cy * cy + cz * cz)
        theta = 0.0
        if s > REDUCED_VERSOR_LEMMA_EPS:
            angle = math.atan2(s, ax * bx + ay * by)
            sin = math.sin(angle)
            rho = (cx * angle / sin, cy * angle / sin, cz * angle / sin)
            theta = math.sqrt(rho[0] * rho[0] + rho[1] * rho[1] + rho[2] * rho[2])
        if theta > DIRECTION_EPS:
            nx, ny, nz = rho[0] / theta, rho[1] / theta, rho[2] / theta
            # rows (−n_z d_y, n_z d_x, 0)·wRv/‖d‖² and n·wRv, negated
            d2 = dist**2
            # (one store per entry: no comprehensions, no list-to-array conversions)
            row, n = J[0], self.n_arm
            for c in range(3):
                row[n + c] = (nz * dy * r0[c] - nz * dx * r1[c]) / d2
                row[n + 3 + c] = -(nx * r0[c] + ny * r1[c] + nz * r2[c])
        push = self.bias * min(1.0, theta / self.bias_width) if self.bias else 0.0
        xdot = -(self.gain * theta + push)
        a = inc01(self.theta_low, self.theta_high, theta)
        relax = self.gain * (self.theta_high - self.theta_low)
        upper = banded_bound(xdot, a, relax, "upper")
        return self._inequality(J, None, upper, xdot, a, phase), theta


class DistanceToTarget(_TargetTask):
    """Keep the horizontal vehicle→target distance r below ``r_max`` (report Q5.4).

    ṙ = −d̂ᵀ P_h wRv v. iCAT: ẋ = gain(r_goal − r), A = Inc(r_max − δ, r_max, 0, 1, r).
    QP: ṙ ≤ banded_bound(ẋ, A, gain·δ) — free below r_max − δ, like iCAT."""

    defaults = {"target": [0.0, 0.0, 0.0], "r_goal": 1.2, "r_max": 1.4, "delta": 0.2, "gain": 0.3}

    def evaluate(self, ctx, phase=1.0):
        dx, dy, r = self._horizontal(ctx)
        J = np.zeros((1, self.nv))
        if r > DIRECTION_EPS:
            r0, r1, _ = ctx.kin.wRv.tolist()
            ux, uy = dx / r, dy / r
            row, n = J[0], self.n_arm
            for c in range(3):
                row[n + c] = -(ux * r0[c] + uy * r1[c])
        xdot = self.gain * (self.r_goal - r)
        a = inc01(self.r_max - self.delta, self.r_max, r)
        upper = banded_bound(xdot, a, self.gain * self.delta, "upper")
        return self._inequality(J, None, upper, xdot, a, phase), r
