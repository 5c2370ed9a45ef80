"""The UVMS task catalogue (docs/tasks.md): one definition serves both solvers.

Every task reads the step's :class:`Context` (the robot kinematics, the sensed altitude, the
measured vehicle velocity) and returns an :class:`hqp.Equality` or :class:`hqp.Inequality` whose
rows act on ``ẏ = [q̇ (7); v (3, in <v>); ω (3, in <v>)]``:

* the **cascaded QP** reads ``J`` with ``target`` (equality objectives) or ``lower``/``upper``
  (inequality objectives written as velocity dampers ``ẋ ≤ λ(x_max − x)``);
* **iCAT** reads ``J`` with ``reference`` (the task reference rate ``ẋ``) and ``activation``
  (the internal bell activation times the mission's sequencing activation).

**One band for both solvers** (docs/fidelity.md). An inequality task's QP bound is built from
its iCAT reference ``r`` and internal activation ``A`` by :func:`banded_bound`: free (no bound)
where ``A = 0``, ``r`` itself where ``A = 1``, and in between relaxed continuously,
``r ∓ c(1 − A)/A`` with ``c`` = gain × band width. So a QP bound acts exactly where iCAT's task
does — never outside its activation band — and moves continuously with the state.

Gains are in 1/s, distances in m, angles in rad; the defaults are docs/tasks.md's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from hqp.robots.transforms import homogeneous, rot

import hqp
from hqp.bells import dec, inc
from hqp.rotations import cart_error, reduced_versor_lemma, saturate

E_Z = np.array([0.0, 0.0, 1.0])
#: Horizontal projection in <w>.
P_HORIZONTAL = np.diag([1.0, 1.0, 0.0])
#: Below this norm a task's direction (tilt axis, misalignment axis, horizontal distance) is
#: undefined; the task row is then zero, which both solvers treat as "nothing to do".
DIRECTION_EPS = 1e-9


@dataclass
class Context:
    """What a task may read at one control step."""

    t: float
    kin: object  # robots kinematics of the current state
    model: object  # robots model
    altitude: float = np.inf  # the sensor's projected altitude a (m); inf when no hit
    nu_measured: np.ndarray | None = None  # measured vehicle velocity [v; ω] in <v> (Q10)


#: Below this internal activation an inequality task's QP bound is dropped (the relaxation
#: c(1 − A)/A exceeds any rate the robot can reach long before: c/A > 1e9 c).
BAND_EPS = 1e-9


def banded_bound(reference: float, activation: float, relax: float, side: str) -> float | None:
    """The QP bound of an inequality task, acting only inside its iCAT activation band.

    ``side = "lower"`` (the task rate must stay above it): ``b = r − c(1 − A)/A``;
    ``side = "upper"``: ``b = r + c(1 − A)/A``; ``None`` (unbounded) when ``A ≤ BAND_EPS``.
    ``r`` is the iCAT reference rate (task units/s), ``A ∈ [0, 1]`` the internal activation and
    ``c = relax`` ≥ 0 the rate scale of the relaxation (gain × band width). At full activation
    the QP asks what iCAT asks (``ẋ ≥ r`` or ``ẋ ≤ r``); towards the band's outer edge the bound
    slides continuously to ±∞, where iCAT's activation reaches 0.
    """
    if activation <= BAND_EPS:
        return None
    slack = relax * (1.0 - activation) / activation
    return reference - slack if side == "lower" else reference + slack


class UVMSTask:
    """Base class: a named task with iCAT parameters. Subclasses implement :meth:`evaluate`."""

    #: Parameter names a scenario file may set, with their defaults.
    defaults: dict = {}
    icat: tuple[float, float, float] = hqp.DEFAULT_ICAT_PARAMS

    def __init__(self, name: str, nv: int, **params):
        unknown = set(params) - set(self.defaults)
        if unknown:
            raise hqp.ConfigurationError(
                f"task {name!r} ({type(self).__name__}): unknown parameter(s) "
                f"{sorted(unknown)}; allowed: {sorted(self.defaults)}"
            )
        self.name = name
        self.nv = nv
        self.n_arm = nv - 6
        for key, value in {**self.defaults, **params}.items():
            setattr(self, key, np.asarray(value, float) if isinstance(value, list) else value)

    def evaluate(self, ctx: Context, phase: float = 1.0) -> tuple[hqp.Task, float]:
        """The task rows at this step and the task's value (for logging and triggers); ``phase`` is
        the sequencing activation a_p of a transition (iCAT), multiplying the activation."""
        raise NotImplementedError

    # helpers ------------------------------------------------------------------------------------
    def _selection(self, start: int, count: int) -> np.ndarray:
        """The constant rows ``[0, I_count, 0]`` picking ``ẏ[start:start + count]`` (cached)."""
        cache = self.__dict__.setdefault("_selections", {})
        if (start, count) not in cache:
            J = np.zeros((count, self.nv))
            J[:, start : start + count] = np.eye(count)
            J.setflags(write=False)
            cache[start, count] = J
        return cache[start, count]

    def _vehicle_rows(self, lin=None, ang=None) -> np.ndarray:
        J = np.zeros((1, self.nv))
        if lin is not None:
            J[0, self.n_arm : self.n_arm + 3] = lin
        if ang is not None:
            J[0, self.n_arm + 3 :] = ang
        return J

    # The rows are built here from the model: trusted construction skips re-validating them.
    def _equality(self, J, xdot, activation, phase):
        a = np.minimum(np.maximum(np.asarray(activation, float) * phase, 0.0), 1.0)
        b = np.asarray(xdot, float).reshape(-1)
        return hqp.Equality.trusted(J, b, name=self.name, activation=a, icat=self.icat)

    def _inequality(self, J, lower, upper, xdot, activation, phase):
        a = np.minimum(np.maximum(np.asarray(activation, float) * phase, 0.0), 1.0)
        return hqp.Inequality.trusted(
            J, lower, upper, name=self.name, reference=xdot, activation=a, icat=self.icat
        )


class Manipulability(UVMSTask):
    """Keep μ = √det(bJe bJeᵀ) high. iCAT: ẋ = gain(target − μ), A = Dec(μ_lo, μ_hi, 0, 1, μ).
    QP: μ̇ ≥ banded_bound(ẋ, A, gain(μ_hi − μ_lo)) — free above μ_hi, like iCAT."""

    defaults = {"gain": 0.1, "target": 0.12, "mu_low": 0.02, "mu_high": 0.05}
    icat = (1e-6, 1e-4, 10.0)

    def evaluate(self, ctx, phase=1.0):
        mu = ctx.kin.manipulability
        J = np.asarray(ctx.kin.manipulability_jacobian, float).reshape(1, -1)
        a = dec(self.mu_low, self.mu_high, 0.0, 1.0, mu)
        xdot = self.gain * (self.target - mu)
        relax = self.gain * (self.mu_high - self.mu_low)
        lower = banded_bound(xdot, a, relax, "lower")
        return self._inequality(J, lower, None, xdot, [a], phase), mu


class HorizontalAttitude(UVMSTask):
    """Keep the vehicle level: φ = RVL(wRvᵀ e_z, e_z) (in <v>), J = [0, nᵀ] on ω, n = φ/‖φ‖.
    iCAT: ẋ = −gain‖φ‖, A = Inc(φ_lo, φ_hi, 0, 1, ‖φ‖).
    QP: d‖φ‖/dt ≤ banded_bound(ẋ, A, gain(φ_hi − φ_lo)) — free below φ_lo, like iCAT.

    Exactly level (‖φ‖ = 0) the tilt has no direction; A = 0 there, so the row is free anyway
    (a zero row: nothing to do for either solver)."""

    defaults = {"gain": 0.1, "phi_low": 0.025, "phi_high": 0.1}

    def evaluate(self, ctx, phase=1.0):
        phi = reduced_versor_lemma(ctx.kin.wRv.T @ E_Z, E_Z)
        tilt = float(np.linalg.norm(phi))
        a = inc(self.phi_low, self.phi_high, 0.0, 1.0, tilt)
        if tilt <= DIRECTION_EPS:
            return self._inequality(self._vehicle_rows(), None, None, 0.0, [a], phase), tilt
        xdot = -self.gain * tilt
        upper = banded_bound(xdot, a, self.gain * (self.phi_high - self.phi_low), "upper")
        J = self._vehicle_rows(ang=phi / tilt)
        return self._inequality(J, None, upper, xdot, [a], phase), tilt


class ToolPosition(UVMSTask):
    """Tool frame to the goal ``wTg``: rows [ω_t; v_t] in <v>, (ang, lin) = CartError(vTg, vTt),
    ẋ = gain·[ang; lin], each 3-block saturated. Equality for both solvers, A = I."""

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
        vTg = np.linalg.inv(kin.wTv) @ self.wTg
        ang, lin = cart_error(vTg, kin.vTt)
        xdot = np.concatenate(
            [saturate(self.gain * ang, self.saturation), saturate(self.gain * lin, self.saturation)]
        )
        error = float(np.linalg.norm(self.wTg[:3, 3] - kin.wTt[:3, 3]))
        return self._equality(kin.tool_jacobian, xdot, np.ones(6), phase), error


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

    def __init__(self, name, nv, **params):
        super().__init__(name, nv, **params)
        if self.components not in ("both", "linear", "angular"):
            raise hqp.ConfigurationError(
                f"task {name!r}: components must be both, linear or angular, "
                f"got {self.components!r}"
            )
        self.wTg = homogeneous(rot(*self.goal[3:]), self.goal[:3])

    def evaluate(self, ctx, phase=1.0):
        kin = ctx.kin
        ang, lin = cart_error(self.wTg, kin.wTv)
        xdot_lin = saturate(self.gain * lin, self.saturation_linear)
        xdot_ang = saturate(self.gain * ang, self.saturation_angular)
        rows = {
            "linear": (kin.vehicle_linear_jacobian, xdot_lin),
            "angular": (kin.vehicle_angular_jacobian, xdot_ang),
        }
        keys = ["linear", "angular"] if self.components == "both" else [self.components]
        J = np.vstack([rows[k][0] for k in keys])
        xdot = np.concatenate([rows[k][1] for k in keys])
        error = float(np.linalg.norm(lin))
        return self._equality(J, xdot, np.ones(J.shape[0]), phase), error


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
        J = np.asarray(ctx.kin.altitude_jacobian, float).reshape(1, -1)
        if not np.isfinite(a):  # no floor in sensor range: nothing to keep away from
            return self._inequality(J, None, None, 0.0, [0.0], phase), a
        h = self.h_min + self.buffer
        act = dec(h, h + self.delta, 0.0, 1.0, a)
        xdot = min(self.gain * (self.h_min - a) + self.bias, self.saturation)
        lower = banded_bound(xdot, act, self.gain * self.delta, "lower")
        return self._inequality(J, lower, None, xdot, [act], phase), a


class Altitude(UVMSTask):
    """Land: J as :class:`MinimumAltitude`, ẋ = gain(target − a), saturated. Equality, A = 1."""

    defaults = {"gain": 0.5, "target": 0.0, "saturation": 0.5}

    def evaluate(self, ctx, phase=1.0):
        a = ctx.altitude
        J = np.asarray(ctx.kin.altitude_jacobian, float).reshape(1, -1)
        err = (self.target - a) if np.isfinite(a) else -self.saturation / max(self.gain, 1e-12)
        xdot = float(np.clip(self.gain * err, -self.saturation, self.saturation))
        return self._equality(J, [xdot], [1.0], phase), a


class _TargetTask(UVMSTask):
    """Shared geometry of the tasks looking at a target: horizontal vehicle→target vector d."""

    def _horizontal(self, ctx):
        d = P_HORIZONTAL @ (np.asarray(self.target, float) - ctx.kin.wTv[:3, 3])
        return d, float(np.linalg.norm(d))


class AlignmentToTarget(_TargetTask):
    """Point x_v at the horizontal projection of the vehicle→target vector (report Q5.2).

    θ = ‖ρ‖, ρ = RVL(i_v, d̂) in <w>; θ̇ = nᵀ(ω_d − ω_v) with ω_d = d × ḋ/‖d‖², ḋ = −P_h wRv v:
    J = nᵀ [0, −[d×] P_h wRv/‖d‖², −wRv]. iCAT: ẋ = −(gain θ + bias·min(1, θ/bias_width)),
    A = Inc(θ_lo, θ_hi, 0, 1, θ). QP: θ̇ ≤ banded_bound(ẋ, A, gain(θ_hi − θ_lo)) — free below
    θ_lo, like iCAT."""

    defaults = {
        "target": [0.0, 0.0, 0.0],
        "gain": 0.5,
        "bias": 0.0,
        "bias_width": 0.05,
        "theta_low": 0.01,
        "theta_high": 0.05,
    }

    def evaluate(self, ctx, phase=1.0):
        kin = ctx.kin
        d, dist = self._horizontal(ctx)
        J = np.zeros((1, self.nv))
        if dist < DIRECTION_EPS:
            return self._inequality(J, None, None, 0.0, [0.0], phase), 0.0
        rho = reduced_versor_lemma(kin.wRv[:, 0], d / dist)
        theta = float(np.linalg.norm(rho))
        if theta > DIRECTION_EPS:
            n = rho / theta
            skew_d = np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
            J[0, self.n_arm : self.n_arm + 3] = -n @ skew_d @ P_HORIZONTAL @ kin.wRv / dist**2
            J[0, self.n_arm + 3 :] = -n @ kin.wRv
        push = self.bias * min(1.0, theta / self.bias_width) if self.bias else 0.0
        xdot = -(self.gain * theta + push)
        a = inc(self.theta_low, self.theta_high, 0.0, 1.0, theta)
        relax = self.gain * (self.theta_high - self.theta_low)
        upper = banded_bound(xdot, a, relax, "upper")
        return self._inequality(J, None, upper, xdot, [a], phase), theta


class DistanceToTarget(_TargetTask):
    """Keep the horizontal vehicle→target distance r below ``r_max`` (report Q5.4).

    ṙ = −d̂ᵀ P_h wRv v. iCAT: ẋ = gain(r_goal − r), A = Inc(r_max − δ, r_max, 0, 1, r).
    QP: ṙ ≤ banded_bound(ẋ, A, gain·δ) — free below r_max − δ, like iCAT."""

    defaults = {"target": [0.0, 0.0, 0.0], "r_goal": 1.2, "r_max": 1.4, "delta": 0.2, "gain": 0.3}

    def evaluate(self, ctx, phase=1.0):
        d, r = self._horizontal(ctx)
        J = np.zeros((1, self.nv))
        if r > DIRECTION_EPS:
            J[0, self.n_arm : self.n_arm + 3] = -(d / r) @ P_HORIZONTAL @ ctx.kin.wRv
        xdot = self.gain * (self.r_goal - r)
        a = inc(self.r_max - self.delta, self.r_max, 0.0, 1.0, r)
        upper = banded_bound(xdot, a, self.gain * self.delta, "upper")
        return self._inequality(J, None, upper, xdot, [a], phase), r


class VehicleNullVelocity(UVMSTask):
    """Non-reactive constraint ``[0, I₆] ẏ = 0`` (report Q6). Equality, A = I."""

    defaults = {}

    def evaluate(self, ctx, phase=1.0):
        J = self._selection(self.n_arm, 6)
        return self._equality(J, np.zeros(6), np.ones(6), phase), 0.0


class JointLimits(UVMSTask):
    """Joint limits: J = [I, 0]. iCAT: ẋ = gain(mid − q), A = A_lo + A_hi with A_lo =
    Dec(jlmin, jlmin + δ), A_hi = Inc(jlmax − δ, jlmax), per joint. QP, per joint:
    q̇ ≥ banded_bound(ẋ, A_lo, gain·δ) near jlmin, q̇ ≤ banded_bound(ẋ, A_hi, gain·δ) near jlmax,
    free elsewhere — the same bands as iCAT."""

    defaults = {"gain": 0.5, "delta": 0.1}

    def evaluate(self, ctx, phase=1.0):
        q, lo, hi = ctx.kin.q, ctx.model.jlmin, ctx.model.jlmax
        J = self._selection(0, self.n_arm)
        a_lo = dec(lo, lo + self.delta, 0.0, 1.0, q)
        a_hi = inc(hi - self.delta, hi, 0.0, 1.0, q)
        xdot = self.gain * ((lo + hi) / 2.0 - q)
        relax = self.gain * self.delta
        lower = [banded_bound(r, a, relax, "lower") for r, a in zip(xdot, a_lo, strict=True)]
        upper = [banded_bound(r, a, relax, "upper") for r, a in zip(xdot, a_hi, strict=True)]
        lower_arr = np.array([-np.inf if b is None else b for b in lower])
        upper_arr = np.array([np.inf if b is None else b for b in upper])
        margin = float(np.min(np.minimum(q - lo, hi - q)))
        return self._inequality(J, lower_arr, upper_arr, xdot, a_lo + a_hi, phase), margin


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
        return self._equality(J, self.gain * err, np.ones(k), phase), float(np.linalg.norm(err))


class VehicleVelocityConstraint(UVMSTask):
    """``[0, I₆] ẏ = ν_measured`` (Q10's second solve). Equality, A = I."""

    defaults = {}

    def evaluate(self, ctx, phase=1.0):
        if ctx.nu_measured is None:
            raise hqp.ConfigurationError(
                f"task {self.name!r} needs a measured vehicle velocity (coordination scheme only)"
            )
        J = self._selection(self.n_arm, 6)
        return self._equality(J, ctx.nu_measured, np.ones(6), phase), 0.0


#: Task types a scenario file may name.
TASK_TYPES: dict[str, type[UVMSTask]] = {
    "manipulability": Manipulability,
    "horizontal_attitude": HorizontalAttitude,
    "tool_position": ToolPosition,
    "vehicle_position": VehiclePosition,
    "minimum_altitude": MinimumAltitude,
    "altitude": Altitude,
    "alignment_to_target": AlignmentToTarget,
    "distance_to_target": DistanceToTarget,
    "vehicle_null_velocity": VehicleNullVelocity,
    "joint_limits": JointLimits,
    "preferred_arm_shape": PreferredArmShape,
    "vehicle_velocity_constraint": VehicleVelocityConstraint,
}


def make_task(kind: str, name: str, nv: int, **params) -> UVMSTask:
    """Instantiate a catalogue task by type name (``hqp.ConfigurationError`` if unknown)."""
    try:
        cls = TASK_TYPES[kind]
    except KeyError:
        raise hqp.ConfigurationError(
            f"unknown task type {kind!r}; known: {', '.join(sorted(TASK_TYPES))}"
        ) from None
    return cls(name, nv, **params)
