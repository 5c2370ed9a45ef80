"""Arm and tool tasks of the catalogue (docs/tasks.md): manipulability, tool pose, joint limits,
preferred arm shape.

Rows act on ``ẏ = [q̇ (n_arm); v (3, in <v>); ω (3, in <v>)]``; gains in 1/s, distances in m,
angles in rad.
"""

from __future__ import annotations

import math

import numpy as np
from hqp.robots.transforms import homogeneous, rot

from hqp.bells import dec, inc

from .task_base import BAND_EPS, UVMSTask, banded_bound, saturated, versor_lemma_floats


class Manipulability(UVMSTask):
    """Keep μ = √det(bJe bJeᵀ) high. iCAT: ẋ = gain(target − μ), A = Dec(μ_lo, μ_hi, 0, 1, μ).
    QP: μ̇ ≥ banded_bound(ẋ, A, gain(μ_hi − μ_lo)) — free above μ_hi, like iCAT."""

    defaults = {"gain": 0.1, "target": 0.12, "mu_low": 0.02, "mu_high": 0.05}
    icat = (1e-6, 1e-4, 10.0)

    def evaluate(self, ctx, phase=1.0):
        kin = ctx.kin
        mu = kin.manipulability
        a = dec(self.mu_low, self.mu_high, 0.0, 1.0, mu)
        xdot = self.gain * (self.target - mu)
        relax = self.gain * (self.mu_high - self.mu_low)
        lower = banded_bound(xdot, a, relax, "lower")
        J = np.asarray(kin.manipulability_jacobian, float).reshape(1, -1)
        return self._inequality(J, lower, None, xdot, a, phase), mu


class ToolPosition(UVMSTask):
    """Tool frame to the goal ``wTg``: rows [ω_t; v_t] in <v>, (ang, lin) = CartError(vTg, vTt),
    ẋ = gain·[ang; lin], each 3-block saturated. Equality for both solvers, A = I.

    ``vTg = wTv⁻¹ wTg``: ``vRg = wRvᵀ wRg``, ``ᵛp_g = wRvᵀ(ʷp_g − ʷp_v)``. The logged error is
    ``‖ʷp_g − ʷp_t‖ = ‖wRv·lin‖ = ‖lin‖``."""

    defaults = {
        "gain": 0.2,
        "saturation": 0.2,
        "goal_position": [0.0, 0.0, 0.0],
        "goal_rpy": [0.0, 0.0, 0.0],
    }

    def __init__(self, name, nv, **params):
        super().__init__(name, nv, **params)
        self.wTg = homogeneous(rot(*self.goal_rpy), self.goal_position)

    def evaluate(self, ctx, phase=1.0):
        kin = ctx.kin
        wRv, vTt = kin.wRv, kin.vTt
        vRg = wRv.T @ self.wTg[:3, :3]
        ang = [-r for r in versor_lemma_floats(vRg, vTt[:3, :3])]
        lin = (wRv.T @ (self.wTg[:3, 3] - kin.wTv[:3, 3]) - vTt[:3, 3]).tolist()
        g, limit = self.gain, self.saturation
        xdot = saturated([g * v for v in ang], limit) + saturated([g * v for v in lin], limit)
        error = math.sqrt(lin[0] * lin[0] + lin[1] * lin[1] + lin[2] * lin[2])
        return self._equality(kin.tool_jacobian, np.array(xdot), None, phase), error


class JointLimits(UVMSTask):
    """Joint limits: J = [I, 0]. iCAT: ẋ = gain(mid − q), A = A_lo + A_hi with A_lo =
    Dec(jlmin, jlmin + δ), A_hi = Inc(jlmax − δ, jlmax), per joint. QP, per joint:
    q̇ ≥ banded_bound(ẋ, A_lo, gain·δ) near jlmin, q̇ ≤ banded_bound(ẋ, A_hi, gain·δ) near jlmax,
    free elsewhere — the same bands as iCAT (:func:`banded_bound` element-wise)."""

    defaults = {"gain": 0.5, "delta": 0.1}
    delta: float  # band width δ (rad), set from the parameters by UVMSTask.__init__

    def _limits(self, model) -> tuple[np.ndarray, ...]:
        """``(jlmin, jlmax, jlmin + δ, jlmax − δ, mid)`` of ``model`` (computed once per model)."""
        cached = self.__dict__.get("_limits_of")
        if cached is None or cached[0] is not model:
            lo, hi = model.jlmin, model.jlmax
            cached = (model, lo, hi, lo + self.delta, hi - self.delta, (lo + hi) / 2.0)
            self._limits_of = cached
        return cached[1:]

    def evaluate(self, ctx, phase=1.0):
        q = ctx.kin.q
        lo, hi, lo_band, hi_band, mid = self._limits(ctx.model)
        J = self._selection(0, self.n_arm)
        a_lo = dec(lo, lo_band, 0.0, 1.0, q)
        a_hi = inc(hi_band, hi, 0.0, 1.0, q)
        xdot = self.gain * (mid - q)
        relax = self.gain * self.delta
        # banded_bound per joint: b = r ∓ c(1 − A)/A where A > BAND_EPS, free (±inf) elsewhere
        lower = np.where(
            a_lo > BAND_EPS, xdot - relax * (1.0 - a_lo) / np.maximum(a_lo, BAND_EPS), -np.inf
        )
        upper = np.where(
            a_hi > BAND_EPS, xdot + relax * (1.0 - a_hi) / np.maximum(a_hi, BAND_EPS), np.inf
        )
        margin = float(np.min(np.minimum(q - lo, hi - q)))
        return self._inequality(J, lower, upper, xdot, a_lo + a_hi, phase), margin


class PreferredArmShape(UVMSTask):
    """Joints to ``q_pref`` (k = its length): J = [I_k, 0], ẋ = gain(q_pref − q₁:k). Equality,
    A = I. The report (Q9.2) and its author's code use all seven joints, q_pref =
    [−0.0031, 1.2586, 0.0128, −1.2460, 0, 0, 0] (``uvms.pas``, gain 0.2); without ``q_pref``
    the model's (the course template's four joints) is used."""

    defaults = {"gain": 0.2, "q_pref": None}

    def evaluate(self, ctx, phase=1.0):
        q_pref = ctx.model.q_pref if self.q_pref is None else np.asarray(self.q_pref, float)
        k = q_pref.size
        J = self._selection(0, k)
        err = q_pref - ctx.kin.q[:k]
        return self._equality(J, self.gain * err, None, phase), math.sqrt(err @ err)
