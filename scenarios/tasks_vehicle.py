"""Vehicle tasks of the catalogue (docs/tasks.md): attitude, pose, altitude, velocity.

Rows act on ``ẏ = [q̇ (n_arm); v (3, in <v>); ω (3, in <v>)]``; gains in 1/s, distances in m,
angles in rad. Single numbers are computed with ``math`` (see :mod:`.task_base`).
"""

from __future__ import annotations

import math

import numpy as np
from hqp.robots.transforms import homogeneous, rot

import hqp
from hqp.rotations import REDUCED_VERSOR_LEMMA_EPS, VERSOR_LEMMA_SIN_EPS

from .task_base import (
    DIRECTION_EPS,
    UVMSTask,
    banded_bound,
    compiled,
    dec01,
    inc01,
    saturated,
    versor_lemma_floats,
)


class HorizontalAttitude(UVMSTask):
    """Keep the vehicle level: φ = RVL(wRvᵀ e_z, e_z) (in <v>), J = [0, nᵀ] on ω, n = φ/‖φ‖.
    iCAT: ẋ = −gain‖φ‖, A = Inc(φ_lo, φ_hi, 0, 1, ‖φ‖).
    QP: d‖φ‖/dt ≤ banded_bound(ẋ, A, gain(φ_hi − φ_lo)) — free below φ_lo, like iCAT.

    Exactly level (‖φ‖ = 0) the tilt has no direction; A = 0 there, so the row is free anyway
    (a zero row: nothing to do for either solver).

    With ``a = wRvᵀ e_z`` (the last row of ``wRv``): ``a × e_z = (a_y, −a_x, 0)``, ``‖a × e_z‖ =
    √(a_x² + a_y²)``, ``θ = atan2(‖a × e_z‖, a_z)`` and ``φ = (a × e_z)·θ/sin θ`` — the reduced
    versor lemma (:func:`hqp.rotations.reduced_versor_lemma`) written out for ``b = e_z``."""

    defaults = {"gain": 0.1, "phi_low": 0.025, "phi_high": 0.1}

    def evaluate(self, ctx, phase=1.0):
        ax, ay, az = ctx.kin.wRv[2].tolist()
        s = math.sqrt(ay * ay + ax * ax)
        if s <= REDUCED_VERSOR_LEMMA_EPS:
            phi_x = phi_y = 0.0
        else:
            theta = math.atan2(s, az)
            sin = math.sin(theta)
            phi_x, phi_y = ay * theta / sin, -ax * theta / sin
        tilt = math.sqrt(phi_x * phi_x + phi_y * phi_y)
        a = inc01(self.phi_low, self.phi_high, tilt)
        if tilt <= DIRECTION_EPS:
            return self._inequality(self._zero_row(), None, None, 0.0, a, phase), tilt
        xdot = -self.gain * tilt
        upper = banded_bound(xdot, a, self.gain * (self.phi_high - self.phi_low), "upper")
        J = np.zeros((1, self.nv))
        J[0, self.n_arm + 3] = phi_x / tilt
        J[0, self.n_arm + 4] = phi_y / tilt
        return self._inequality(J, None, upper, xdot, a, phase), tilt


class VehiclePosition(UVMSTask):
    """Vehicle to the goal pose: rows [wRv v; wRv ω] (world frame), (ang, lin) = CartError(wTg,
    wTv), ẋ = gain·[lin; ang] saturated per block. Equality, A = I. ``components`` selects
    ``both``, ``linear`` or ``angular`` rows."""

    defaults = {
        "gain": 0.5,
        "saturation_linear": 0.5,
        "saturation_angular": 0.3,
        "goal": [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        "components": "both",
    }
    gain: float  # 1/s, set from the parameters by UVMSTask.__init__
    saturation_linear: float  # m/s
    saturation_angular: float  # rad/s

    def __init__(self, name, nv, **params):
        super().__init__(name, nv, **params)
        if self.components not in ("both", "linear", "angular"):
            raise hqp.ConfigurationError(
                f"task {name!r}: components must be both, linear or angular, "
                f"got {self.components!r}"
            )
        self.wTg = homogeneous(rot(*self.goal[3:]), self.goal[:3])
        self._goal_position = self.wTg[:3, 3].tolist()
        self._wRg = self.wTg[:3, :3].copy()
        self._linear = self.components in ("both", "linear")
        self._angular = self.components in ("both", "angular")
        self._goal = np.vstack((self._wRg, self.wTg[:3, 3]))  # (4 × 3: the kernel's goal)
        # the kernel's (linear, angular) saturations, −1 for a block left out
        self._limits = np.array(
            [
                float(self.saturation_linear) if self._linear else -1.0,
                float(self.saturation_angular) if self._angular else -1.0,
            ]
        )

    def evaluate(self, ctx, phase=1.0):
        kin = ctx.kin
        m = 6 if self._linear and self._angular else 3
        J, xdot = np.zeros((m, self.nv)), np.empty(m)
        # the position error, the versor lemma, the saturations and the wRv blocks of J in one
        # call (scenarios/pose_compiled)
        error, ok = compiled("pose_compiled.vehicle_rows")(
            kin.wRv, kin.eta, self._goal, self.gain, self._limits, VERSOR_LEMMA_SIN_EPS, J, xdot
        )
        if not ok:  # antiparallel to the goal: the reference versor lemma's special case
            J, xdot, error = self.reference_rows(kin)
        return self._rows(J, xdot, phase), error

    def reference_rows(self, kin) -> tuple[np.ndarray, np.ndarray, float]:
        """``(J, ẋ, ‖lin‖)`` by numpy and floats: the readable path of the compiled
        :func:`.pose_compiled.vehicle_rows`, and its fallback at antiparallel frames."""
        wRv = kin.wRv
        # CartError(wTg, wTv): ang = −ρ(wRg, wRv), lin = wp_g − wp_v
        rx, ry, rz = versor_lemma_floats(self._wRg, wRv)
        x, y, z = kin.eta[:3].tolist()  # ʷp_v (= wTv[:3, 3]; no 4 × 4 wTv built)
        gx, gy, gz = self._goal_position
        lin = [gx - x, gy - y, gz - z]
        g = self.gain
        n = self.n_arm
        # (written out, no comprehensions: each is a function call at every step)
        g_lin = [g * lin[0], g * lin[1], g * lin[2]]
        g_ang = [g * -rx, g * -ry, g * -rz]
        if self._linear and self._angular:
            xdot = saturated(g_lin, self.saturation_linear) + saturated(
                g_ang, self.saturation_angular
            )
            J = np.zeros((6, self.nv))
            J[:3, n : n + 3] = wRv
            J[3:, n + 3 :] = wRv
        elif self._linear:
            xdot = saturated(g_lin, self.saturation_linear)
            J = np.zeros((3, self.nv))
            J[:, n : n + 3] = wRv
        else:
            xdot = saturated(g_ang, self.saturation_angular)
            J = np.zeros((3, self.nv))
            J[:, n + 3 :] = wRv
        error = math.sqrt(lin[0] * lin[0] + lin[1] * lin[1] + lin[2] * lin[2])
        return J, np.array(xdot), error


def _altitude_row(ctx) -> np.ndarray:
    """World-z velocity of the vehicle origin, ``[0, e_zᵀ wRv, 0]`` (1 × nv)."""
    J = ctx.kin.altitude_jacobian
    return J if J.ndim == 2 else np.asarray(J, float).reshape(1, -1)


class MinimumAltitude(UVMSTask):
    """Stay ``h_min`` above the floor: J = [0, e_zᵀ wRv, 0] (flat-floor assumption).

    The report's task (Q2.2): ẋ = gain(h_min − a) + bias with a bias of +1 m/s "to prevent the
    reference rate from converging to small values", activation A = Dec(h, h + Δ, 0, 1, a) over
    [h, h + Δ], h = h_min + buffer (the report's optional safety buffer, default 0; Δ = 0.5 m).
    Defaults gain 0.2, bias 1 are the author's code (``0.2*(ma-a)+1``, quachpas/
    cooperative-robotics-project, ComputeTaskReferences.m). QP: ȧ ≥ banded_bound(ẋ, A, gain·Δ)
    — free above h + Δ, like iCAT, and at full activation the same climb rate (bias included).
    ``saturation`` (default ∞) caps the reference."""

    defaults = {
        "h_min": 1.0,
        "delta": 0.5,
        "gain": 0.2,
        "bias": 1.0,
        "buffer": 0.0,
        "saturation": float("inf"),
    }

    def evaluate(self, ctx, phase=1.0):
        a = ctx.altitude
        J = _altitude_row(ctx)
        if not math.isfinite(a):  # no floor in sensor range: nothing to keep away from
            return self._inequality(J, None, None, 0.0, 0.0, phase), a
        h = self.h_min + self.buffer
        act = dec01(h, h + self.delta, a)
        xdot = min(self.gain * (self.h_min - a) + self.bias, self.saturation)
        lower = banded_bound(xdot, act, self.gain * self.delta, "lower")
        return self._inequality(J, lower, None, xdot, act, phase), a


class Altitude(UVMSTask):
    """Land: J as :class:`MinimumAltitude`, ẋ = gain(target − a), saturated. Equality, A = 1."""

    defaults = {"gain": 0.5, "target": 0.0, "saturation": 0.5}

    def evaluate(self, ctx, phase=1.0):
        a = ctx.altitude
        err = (self.target - a) if math.isfinite(a) else -self.saturation / max(self.gain, 1e-12)
        xdot = min(max(self.gain * err, -self.saturation), self.saturation)
        return self._rows(_altitude_row(ctx), np.array((xdot,)), phase), a


class VehicleNullVelocity(UVMSTask):
    """Non-reactive constraint ``[0, I₆] ẏ = 0`` (report Q6). Equality, A = I."""

    defaults = {}

    def evaluate(self, ctx, phase=1.0):
        return self._rows(self._selection(self.n_arm, 6), self._zeros(6), phase), 0.0


class VehicleVelocityConstraint(UVMSTask):
    """``[0, I₆] ẏ = ν_measured`` (Q10's second solve). Equality, A = I."""

    defaults = {}

    def evaluate(self, ctx, phase=1.0):
        if ctx.nu_measured is None:
            raise hqp.ConfigurationError(
                f"task {self.name!r} needs a measured vehicle velocity (coordination scheme only)"
            )
        J = self._selection(self.n_arm, 6)
        return self._equality(J, ctx.nu_measured, None, phase), 0.0
