"""Arm and tool tasks of the catalogue (docs/tasks.md): manipulability, tool pose, joint limits,
preferred arm shape.

Rows act on ``ẏ = [q̇ (n_arm); v (3, in <v>); ω (3, in <v>)]``; gains in 1/s, distances in m,
angles in rad.
"""

from __future__ import annotations

import math

import numpy as np
from hqp.robots.transforms import homogeneous, rot

import hqp
from hqp.rotations import VERSOR_LEMMA_SIN_EPS

from .task_base import (
    BAND_EPS,
    UVMSTask,
    banded_bound,
    compiled,
    dec01,
    saturated,
    versor_lemma_floats,
)


class Manipulability(UVMSTask):
    """Keep μ = √det(bJe bJeᵀ) high. iCAT: ẋ = gain(target − μ), A = Dec(μ_lo, μ_hi, 0, 1, μ).
    QP: μ̇ ≥ banded_bound(ẋ, A, gain(μ_hi − μ_lo)) — free above μ_hi, like iCAT."""

    defaults = {"gain": 0.1, "target": 0.12, "mu_low": 0.02, "mu_high": 0.05}
    icat = (1e-6, 1e-4, 10.0)

    def evaluate(self, ctx, phase=1.0):
        kin = ctx.kin
        mu = kin.manipulability
        a = dec01(self.mu_low, self.mu_high, mu)
        xdot = self.gain * (self.target - mu)
        relax = self.gain * (self.mu_high - self.mu_low)
        lower = banded_bound(xdot, a, relax, "lower")
        J = kin.manipulability_jacobian  # 1 × nv from the kinematics (a row given flat: as one)
        if J.ndim != 2:
            J = np.asarray(J, float).reshape(1, -1)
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
    gain: float  # 1/s, set from the parameters by UVMSTask.__init__
    saturation: float  # per 3-block, of the reference rate

    def __init__(self, name, nv, **params):
        super().__init__(name, nv, **params)
        self.wTg = homogeneous(rot(*self.goal_rpy), self.goal_position)
        self._wRg = self.wTg[:3, :3].copy()
        self._goal_position = self.wTg[:3, 3].copy()
        self._goal = np.vstack((self._wRg, self._goal_position))  # (4 × 3: the kernel's goal)

    def evaluate(self, ctx, phase=1.0):
        kin = ctx.kin
        xdot = np.empty(6)
        # vRg, the versor lemma, lin and the saturations in one call (scenarios/pose_compiled)
        error, ok = compiled("pose_compiled.tool_rows")(
            kin.wRv, kin.vTt, kin.eta, self._goal, self.gain, self.saturation,
            VERSOR_LEMMA_SIN_EPS, xdot,
        )  # fmt: skip
        if not ok:  # antiparallel frames: the reference versor lemma's special case
            xdot, error = self.reference_rows(kin)
        return self._rows(kin.tool_jacobian, xdot, phase), error

    def reference_rows(self, kin) -> tuple[np.ndarray, float]:
        """``(ẋ, ‖lin‖)`` by numpy (BLAS products) and floats: the readable path of the compiled
        :func:`.pose_compiled.tool_rows`, and its fallback at antiparallel frames."""
        wRv, vTt = kin.wRv, kin.vTt
        wRv_t = wRv.T
        rx, ry, rz = versor_lemma_floats(np.dot(wRv_t, self._wRg), vTt[:3, :3])
        # ʷp_v = η[:3], the same numbers as wTv[:3, 3] without building the 4 × 4 wTv
        lin = (np.dot(wRv_t, self._goal_position - kin.eta[:3]) - vTt[:3, 3]).tolist()
        g, limit = self.gain, self.saturation
        xdot = saturated([g * -rx, g * -ry, g * -rz], limit) + saturated(
            [g * lin[0], g * lin[1], g * lin[2]], limit
        )
        error = math.sqrt(lin[0] * lin[0] + lin[1] * lin[1] + lin[2] * lin[2])
        return np.array(xdot), error


class JointLimits(UVMSTask):
    """Joint limits: J = [I, 0]. iCAT: ẋ = gain(mid − q), A = A_lo + A_hi with A_lo =
    Dec(jlmin, jlmin + δ), A_hi = Inc(jlmax − δ, jlmax), per joint. QP, per joint:
    q̇ ≥ banded_bound(ẋ, A_lo, gain·δ) near jlmin, q̇ ≤ banded_bound(ẋ, A_hi, gain·δ) near jlmax,
    free elsewhere — the same bands as iCAT (:func:`banded_bound` element-wise)."""

    defaults = {"gain": 0.5, "delta": 0.1}
    delta: float  # band width δ (rad), set from the parameters by UVMSTask.__init__

    def _limits(self, model) -> np.ndarray:
        """Per joint ``jlmin, jlmax, jlmin + δ, jlmax − δ, mid`` of ``model`` (5 × n_arm, computed
        once per model)."""
        cached = self.__dict__.get("_limits_of")
        if cached is None or cached[0] is not model:
            lo, hi = model.jlmin, model.jlmax
            limits = np.array([lo, hi, lo + self.delta, hi - self.delta, (lo + hi) / 2.0])
            cached = self._limits_of = (model, limits)
        return cached[1]

    def evaluate(self, ctx, phase=1.0):
        rows = np.empty((4, self.n_arm))  # lower, upper, ẋ, activation
        # per joint: the bells, banded_bound on each side, clip(A·a_p) (scenarios/tasks_compiled)
        margin = compiled("tasks_compiled.joint_limit_rows")(
            ctx.kin.q, self._limits(ctx.model), self.gain, self.gain * self.delta, float(phase),
            BAND_EPS, rows,
        )  # fmt: skip
        task = hqp.Inequality.trusted(
            self._selection(0, self.n_arm),
            rows[0],
            rows[1],
            name=self.name,
            reference=rows[2],
            activation=rows[3],
            icat=self.icat,
        )
        return task, margin


class PreferredArmShape(UVMSTask):
    """Joints to ``q_pref`` (k = its length): J = [I_k, 0], ẋ = gain(q_pref − q₁:k). Equality,
    A = I. The report (Q9.2) and its author's code use all seven joints, q_pref =
    [−0.0031, 1.2586, 0.0128, −1.2460, 0, 0, 0] (``uvms.pas``, gain 0.2); without ``q_pref``
    the model's (the course template's four joints) is used."""

    defaults = {"gain": 0.2, "q_pref": None}

    def __init__(self, name, nv, **params):
        super().__init__(name, nv, **params)
        if self.q_pref is not None:
            self.q_pref = np.asarray(self.q_pref, float)

    def evaluate(self, ctx, phase=1.0):
        q_pref = ctx.model.q_pref if self.q_pref is None else self.q_pref
        k = q_pref.size
        J = self._selection(0, k)
        q = ctx.kin.q
        err = q_pref - (q if k == q.size else q[:k])  # (no slice view for the whole arm)
        return self._rows(J, self.gain * err, phase), math.sqrt(err.dot(err))
