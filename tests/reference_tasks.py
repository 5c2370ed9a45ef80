"""Readable numpy versions of the catalogue tasks whose rows are assembled in floats
(scenarios/tasks_*.py, issue 9e): the code as it was before, kept as the reference the fast
assembly is tested against (tests/test_fast_assembly.py).

Each class overrides only ``evaluate`` of its catalogue task; everything else (parameters,
helpers, the trusted constructors) is shared.
"""

from __future__ import annotations

import math

import numpy as np
from hqp.scenarios import tasks as T
from hqp.scenarios.task_base import BAND_EPS, DIRECTION_EPS, banded_bound, saturated
from hqp.scenarios.task_base import versor_lemma_floats as vl

from hqp.bells import dec, inc
from hqp.rotations import REDUCED_VERSOR_LEMMA_EPS


class VehiclePosition(T.VehiclePosition):
    def evaluate(self, ctx, phase=1.0):
        kin = ctx.kin
        wRv = kin.wRv
        ang = [-r for r in vl(self.wTg[:3, :3], wRv)]
        x, y, z = kin.wTv[:3, 3].tolist()
        gx, gy, gz = self.wTg[:3, 3].tolist()
        lin = [gx - x, gy - y, gz - z]
        g = self.gain
        xdot_lin = saturated([g * v for v in lin], self.saturation_linear)
        xdot_ang = saturated([g * v for v in ang], self.saturation_angular)
        n = self.n_arm
        rows = 3 * (self._linear + self._angular)
        J = np.zeros((rows, self.nv))
        if self._linear:
            J[:3, n : n + 3] = wRv
        if self._angular:
            J[rows - 3 :, n + 3 :] = wRv
        xdot = np.array(
            (xdot_lin if self._linear else []) + (xdot_ang if self._angular else []), float
        )
        error = math.sqrt(lin[0] * lin[0] + lin[1] * lin[1] + lin[2] * lin[2])
        return self._equality(J, xdot, None, phase), error


def _horizontal(task, ctx):
    tx, ty = float(task.target[0]), float(task.target[1])
    x, y = ctx.kin.wTv[:2, 3].tolist()
    dx, dy = tx - x, ty - y
    return dx, dy, math.sqrt(dx * dx + dy * dy)


class AlignmentToTarget(T.AlignmentToTarget):
    def evaluate(self, ctx, phase=1.0):
        wRv = ctx.kin.wRv
        dx, dy, dist = _horizontal(self, ctx)
        J = np.zeros((1, self.nv))
        if dist < DIRECTION_EPS:
            return self._inequality(J, None, None, 0.0, 0.0, phase), 0.0
        ax, ay, az = wRv[:, 0].tolist()
        bx, by = dx / dist, dy / dist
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
            J[0, self.n_arm : self.n_arm + 3] = (nz * dy * wRv[0] - nz * dx * wRv[1]) / dist**2
            J[0, self.n_arm + 3 :] = -(nx * wRv[0] + ny * wRv[1] + nz * wRv[2])
        push = self.bias * min(1.0, theta / self.bias_width) if self.bias else 0.0
        xdot = -(self.gain * theta + push)
        a = inc(self.theta_low, self.theta_high, 0.0, 1.0, theta)
        relax = self.gain * (self.theta_high - self.theta_low)
        upper = banded_bound(xdot, a, relax, "upper")
        return self._inequality(J, None, upper, xdot, a, phase), theta


class DistanceToTarget(T.DistanceToTarget):
    def evaluate(self, ctx, phase=1.0):
        dx, dy, r = _horizontal(self, ctx)
        J = np.zeros((1, self.nv))
        if r > DIRECTION_EPS:
            wRv = ctx.kin.wRv
            J[0, self.n_arm : self.n_arm + 3] = -((dx / r) * wRv[0] + (dy / r) * wRv[1])
        xdot = self.gain * (self.r_goal - r)
        a = inc(self.r_max - self.delta, self.r_max, 0.0, 1.0, r)
        upper = banded_bound(xdot, a, self.gain * self.delta, "upper")
        return self._inequality(J, None, upper, xdot, a, phase), r


class ToolPosition(T.ToolPosition):
    def evaluate(self, ctx, phase=1.0):
        kin = ctx.kin
        wRv, vTt = kin.wRv, kin.vTt
        vRg = wRv.T @ self.wTg[:3, :3]
        ang = [-r for r in vl(vRg, vTt[:3, :3])]
        lin = (wRv.T @ (self.wTg[:3, 3] - kin.wTv[:3, 3]) - vTt[:3, 3]).tolist()
        g, limit = self.gain, self.saturation
        xdot = saturated([g * v for v in ang], limit) + saturated([g * v for v in lin], limit)
        error = math.sqrt(lin[0] * lin[0] + lin[1] * lin[1] + lin[2] * lin[2])
        J = kin._J_tool[kin._model._tool_rows_cols]  # Pinocchio's tool Jacobian, reordered
        return self._equality(J, np.array(xdot), None, phase), error


class JointLimits(T.JointLimits):
    def evaluate(self, ctx, phase=1.0):
        q = ctx.kin.q
        lo, hi = ctx.model.jlmin, ctx.model.jlmax
        lo_band, hi_band, mid = lo + self.delta, hi - self.delta, (lo + hi) / 2.0
        J = self._selection(0, self.n_arm)
        a_lo = dec(lo, lo_band, 0.0, 1.0, q)
        a_hi = inc(hi_band, hi, 0.0, 1.0, q)
        xdot = self.gain * (mid - q)
        relax = self.gain * self.delta
        lower = np.where(
            a_lo > BAND_EPS, xdot - relax * (1.0 - a_lo) / np.maximum(a_lo, BAND_EPS), -np.inf
        )
        upper = np.where(
            a_hi > BAND_EPS, xdot + relax * (1.0 - a_hi) / np.maximum(a_hi, BAND_EPS), np.inf
        )
        margin = float(np.min(np.minimum(q - lo, hi - q)))
        return self._inequality(J, lower, upper, xdot, a_lo + a_hi, phase), margin


class PreferredArmShape(T.PreferredArmShape):
    def evaluate(self, ctx, phase=1.0):
        q_pref = ctx.model.q_pref if self.q_pref is None else np.asarray(self.q_pref, float)
        k = q_pref.size
        J = self._selection(0, k)
        err = q_pref - ctx.kin.q[:k]
        return self._equality(J, self.gain * err, None, phase), math.sqrt(err @ err)


#: Catalogue type name -> its readable reference (tasks assembled as before issue 9e).
REFERENCES = {
    "vehicle_position": VehiclePosition,
    "alignment_to_target": AlignmentToTarget,
    "distance_to_target": DistanceToTarget,
    "tool_position": ToolPosition,
    "joint_limits": JointLimits,
    "preferred_arm_shape": PreferredArmShape,
}
