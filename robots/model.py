"""The UVMS model: a Pinocchio free-flyer model plus the conventions of docs/conventions.md,
docs/robots.md.

:func:`load` gives the two robots of the exercises (``"robust"``, ``"dexrov"``) with the MARIS
arm from the shipped URDFs, or with another arm (``arm="panda"`` / ``"xarm7"`` / an
:class:`~robots.catalog.ArmSpec`) mounted by :func:`robots.builder.build_uvms`.

Hot path: :meth:`UVMSModel.kinematics` (or :meth:`UVMSModel.trusted_kinematics` for a control
loop's own state arrays, no re-validation) does one Pinocchio pass (``computeJointJacobians``,
then the two frame Jacobians and the tool frame's placement) on a preallocated ``pin.Data``
into a preallocated configuration and copies out the tool pose and the two frame Jacobians;
every index array used to reorder Pinocchio's ``[free flyer; arm]`` columns and
``[linear; angular]`` rows into the control order is built once here.
"""

from __future__ import annotations

from functools import cache, lru_cache

import numpy as np
import pinocchio as pin

from . import integration
from .builder import TOOL_FRAME, add_tool_frame, build_uvms
from .catalog import ARMS, MARIS_JLMAX, MARIS_JLMIN, VEHICLES, ArmSpec
from .errors import ConfigurationError, UnknownRobotError
from .kinematics import ANGULAR_FIRST, Kinematics
from .transforms import inverse
from .validation import homogeneous_matrix, scalar, vector

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


# ---------------------------------------------------------------------------------------------
# Pinocchio returns 3-D tensors (kinematic Hessians) from a column-major Eigen::Tensor; some
# binding versions hand the raw column-major buffer over as a C-ordered array, which scrambles
# the indices. Detect the layout once on a two-joint chain whose Hessian has known zeros.


@lru_cache(maxsize=1)
def _hessian_is_column_major() -> bool:
    chain = pin.Model()
    j1 = chain.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), "j1")
    j2 = chain.addJoint(j1, pin.JointModelRX(), pin.SE3(np.eye(3), np.array([0.0, 0.0, 1.0])), "j2")
    data = chain.createData()
    pin.computeJointKinematicHessians(chain, data, np.array([0.3, 0.5]))
    raw = pin.getJointKinematicHessian(chain, data, j2, pin.ReferenceFrame.WORLD)
    # In WORLD, column j of a serial chain depends only on earlier joints: H[:, j, k] = 0, k ≥ j
    candidates = {False: raw, True: raw.reshape(-1).reshape(raw.shape, order="F")}
    for column_major, H in candidates.items():
        if np.abs(H[:, 0, :]).max() < 1e-12 and np.abs(H[:, 1, 1]).max() < 1e-12:
            if np.abs(H[:, 1, 0]).max() > 1e-3:
                return column_major
    raise ConfigurationError("cannot make sense of pinocchio's kinematic Hessian layout")


def kinematic_hessian(raw: np.ndarray) -> np.ndarray:
    """A Pinocchio Hessian as ``H[:, j, k] = ∂J[:, j]/∂q_k`` (6 × nv × nv)."""
    return raw.reshape(-1).reshape(raw.shape, order="F") if _hessian_is_column_major() else raw


# ---------------------------------------------------------------------------------------------


def _checked_structure(model: pin.Model, name: str, base_frame: str, flange_frame: str):
    """The base frame of a UVMS model, after checking its structure: a free flyer as joint 1,
    1-DoF arm joints, both frames present, the base fixed to the vehicle."""
    if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
        raise ConfigurationError(f"{name}: joint 1 must be the vehicle's free flyer")
    bad = [
        model.names[j]
        for j in range(2, model.njoints)
        if model.joints[j].nq != 1 or model.joints[j].nv != 1
    ]
    if bad:
        raise ConfigurationError(f"{name}: arm joints {bad} are not 1-DoF")
    for frame in (base_frame, flange_frame):
        if not model.existFrame(frame):
            raise ConfigurationError(f"{name}: no frame {frame!r}")
    base = model.frames[model.getFrameId(base_frame)]
    if base.parentJoint != 1:
        raise ConfigurationError(f"{name}: base frame {base_frame!r} is not fixed to the vehicle")
    return base


class UVMSModel:
    """A floating vehicle with an arm; see :func:`load`.

    Attributes: ``name``, ``n_arm``, ``nv`` (= n_arm + 6), ``jlmin``/``jlmax`` (n_arm,) rad,
    ``q0`` (n_arm,) initial joints, ``q_pref`` (4,) or None, ``vTb``/``eTt`` (4×4),
    ``has_altitude_sensor``, ``pin_model`` (the Pinocchio model; its free flyer is
    ``root_joint`` and its world is the world of :meth:`pinocchio_configuration`).
    """

    def __init__(
        self,
        pin_model: pin.Model,
        *,
        name: str,
        base_frame: str,
        flange_frame: str,
        eTt: np.ndarray | None = None,
        q0: np.ndarray | None = None,
        q_pref: np.ndarray | None = None,
        jlmin: np.ndarray | None = None,
        jlmax: np.ndarray | None = None,
        has_altitude_sensor: bool = False,
    ) -> None:
        model = pin.Model(pin_model)  # own copy: the tool frame is moved below
        base = _checked_structure(model, name, base_frame, flange_frame)

        self.name = name
        self.n_arm = model.nv - 6
        self.nv = model.nv
        self.base_frame = base_frame
        self.flange_frame = flange_frame
        self.has_altitude_sensor = has_altitude_sensor
        self.eTt = np.eye(4) if eTt is None else homogeneous_matrix("eTt", eTt)
        self._tool_id = add_tool_frame(model, flange_frame, self.eTt, TOOL_FRAME)
        self._flange_id = model.getFrameId(flange_frame)
        tool_frame, flange = model.frames[self._tool_id], model.frames[self._flange_id]
        # eTt = I (every catalogue robot): the tool frame is the flange frame, placement for
        # placement, so Pinocchio gives both the same Jacobian and one call serves both
        self._tool_is_flange = tool_frame.parentJoint == flange.parentJoint and np.array_equal(
            tool_frame.placement.homogeneous, flange.placement.homogeneous
        )
        self.pin_model = model
        self._data = model.createData()

        n = self.n_arm
        urdf_min = np.array(model.lowerPositionLimit[7:], dtype=float)
        urdf_max = np.array(model.upperPositionLimit[7:], dtype=float)
        self.jlmin = urdf_min if jlmin is None else vector("jlmin", jlmin, n)
        self.jlmax = urdf_max if jlmax is None else vector("jlmax", jlmax, n)
        # zeros may violate a URDF limit (Panda joint 4 ≤ −0.0698): clip into the range
        self.q0 = (
            np.clip(np.zeros(n), self.jlmin, self.jlmax) if q0 is None else vector("q0", q0, n)
        )
        self.q_pref = None if q_pref is None else np.array(q_pref, dtype=float)

        # constant mounting: the base frame sits on the free flyer's joint, so its placement
        # relative to the joint is vTb (<v> is the free-flyer joint frame)
        self.vTb = base.placement.homogeneous.copy()
        self._bTv = inverse(self.vTb)
        self._bRv6 = np.kron(np.eye(2), self._bTv[:3, :3])  # diag(bRv, bRv)
        self._tTe = inverse(self.eTt)  # the flange in the tool frame

        # Pinocchio: configuration [p; quat(x,y,z,w); q], tangent [v; ω; q̇] (free flyer first)
        self._q_pin_vehicle_at_identity = pin.neutral(model)
        self._col_order = np.concatenate((np.arange(6, self.nv), np.arange(6)))
        self._tool_rows_cols = np.ix_(ANGULAR_FIRST, self._col_order)
        self._se3_buffer = pin.neutral(model)
        self._q_pin_buffer = pin.neutral(model)  # kinematics' configuration, overwritten

    # ---- kinematics -------------------------------------------------------------------------

    def kinematics(self, eta, q) -> Kinematics:
        """Kinematics at vehicle pose ``η = [x, y, z, roll, pitch, yaw]`` (m, rad; world z up)
        and joint angles ``q`` (n_arm,) rad. ShapeError / NonFiniteError on bad input."""
        return self.trusted_kinematics(vector("eta", eta, 6), vector("q", q, self.n_arm))

    def trusted_kinematics(self, eta: np.ndarray, q: np.ndarray) -> Kinematics:
        """:meth:`kinematics` without validation, for a caller that owns its state arrays (the
        simulator): ``eta`` (6,) and ``q`` (n_arm,) finite float64 arrays, kept by the result
        (not copied), so the caller must not modify them afterwards."""
        q_pin = self._q_pin_buffer
        q_pin[7:] = q
        model, data, tool = self.pin_model, self._data, self._tool_id
        pin.computeJointJacobians(model, data, q_pin)  # includes the forward kinematics
        J_tool = pin.getFrameJacobian(model, data, tool, _LWA)
        if self._tool_is_flange:
            J_flange = J_tool  # (read only by Kinematics, never written)
        else:
            J_flange = pin.getFrameJacobian(model, data, self._flange_id, _LWA)
        # Only the tool frame's placement is read: updateFramePlacement (one frame) instead of
        # updateFramePlacements (all of them), and its returned SE3 instead of data.oMf[...]
        # (indexing oMf copies the whole vector's proxy first). Same product oMi·placement.
        vTt = pin.updateFramePlacement(model, data, tool).homogeneous
        return Kinematics(self, eta, q, vTt, J_flange, J_tool)

    def pinocchio_vehicle_frame_configuration(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio configuration of joints ``q`` with the free flyer at the identity (the
        frame :meth:`kinematics` evaluates in: Pinocchio's world is ``<v>``)."""
        q_pin = self._q_pin_vehicle_at_identity.copy()
        q_pin[7:] = q
        return q_pin

    def _flange_jacobian_derivatives(self, q_pin: np.ndarray) -> np.ndarray:
        """``[k] = ∂bJe/∂q_k`` (n × 6 × n) at the Pinocchio configuration ``q_pin`` (vehicle at
        identity), from ``computeJointKinematicHessians`` + ``getFrameKinematicHessian``."""
        model, data = self.pin_model, self._data
        pin.computeJointKinematicHessians(model, data, q_pin)  # recomputes data.J for q_pin
        pin.updateFramePlacement(model, data, self._flange_id)
        H = kinematic_hessian(pin.getFrameKinematicHessian(model, data, self._flange_id, _LWA))
        # H[r, 6+j, 6+k] = ∂J[r, j]/∂q_k in <v>, rows [v; ω]  →  [k] = diag(bRv, bRv)·(rows ω; v)
        # (a broadcast matmul: ~5x faster than the equivalent einsum at these sizes)
        dJ = H[ANGULAR_FIRST, 6:, 6:].transpose(2, 0, 1)
        return np.matmul(self._bRv6, dJ)

    # ---- integration -----------------------------------------------------------------------

    def integrate(
        self, eta, q, ydot, dt: float, method: str = "euler-rpy"
    ) -> tuple[np.ndarray, np.ndarray]:
        """State after applying ``ẏ = [q̇; v; ω]`` (rad/s, m/s, rad/s in ``<v>``) for ``dt`` s.

        ``method``: ``"euler-rpy"`` (default, docs/conventions.md) or ``"se3"`` (Pinocchio
        exponential);
        see :mod:`robots.integration`. Returns new arrays ``(η, q)``.
        """
        eta = vector("eta", eta, 6)
        q = vector("q", q, self.n_arm)
        ydot = vector("ydot", ydot, self.nv)
        dt = scalar("dt", dt, positive=True)
        if method == "euler-rpy":
            return integration.euler_rpy_step(eta, q, ydot, dt)
        if method == "se3":
            return integration.se3_step(self.pin_model, self._se3_buffer, eta, q, ydot, dt)
        raise ConfigurationError(
            f"unknown integration method {method!r}; use one of {integration.METHODS}"
        )

    # ---- helpers -----------------------------------------------------------------------------

    def pinocchio_configuration(self, eta, q) -> np.ndarray:
        """Pinocchio configuration ``[p; quat(x, y, z, w); q]`` of ``(η, q)`` in the world
        (e.g. for a viewer); :meth:`kinematics` does not need it."""
        eta = vector("eta", eta, 6)
        q = vector("q", q, self.n_arm)
        q_pin = pin.neutral(self.pin_model)
        q_pin[:3] = eta[:3]
        q_pin[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(*eta[3:])).coeffs()
        q_pin[7:] = q
        return q_pin

    def __repr__(self) -> str:
        return f"UVMSModel({self.name!r}, n_arm={self.n_arm})"


# ---------------------------------------------------------------------------------------------
# Catalogue loading


@cache
def _parsed_model(vehicle: str, arm: str) -> pin.Model:
    """Parse (once per process) the Pinocchio model of a catalogue vehicle/arm pair."""
    vspec = VEHICLES[vehicle]
    if arm == "maris":
        return pin.buildModelFromUrdf(str(vspec.urdf_path()), pin.JointModelFreeFlyer())
    return _build_with_arm(vehicle, ARMS[arm])


def _build_with_arm(vehicle: str, arm: ArmSpec) -> pin.Model:
    vspec = VEHICLES[vehicle]
    return build_uvms(
        vspec.vehicle_urdf_path(),
        arm.urdf(),
        base_frame=arm.base_frame,
        flange_frame=arm.flange_frame,
        vTb=vspec.vTb,
        locked_joints=arm.locked_joints,
        locked_values=arm.locked_values,
    )


def load(name: str, arm: str | ArmSpec = "maris", *, eTt=None) -> UVMSModel:
    """A catalogue robot: ``name`` in ``{"robust", "dexrov"}``, ``arm`` in
    ``{"maris", "panda", "xarm7"}`` or any :class:`~robots.catalog.ArmSpec`; ``eTt`` (4×4) the
    tool in the flange (default identity). Unknown names raise :class:`UnknownRobotError`.

    With MARIS, ``q0`` is the docs/robots.md initial configuration of that vehicle and ``jlmin``,
    ``jlmax``, ``q_pref`` the values of docs/robots.md; with another arm ``q0`` is zero (clipped
    into the
    URDF limits), the limits are the URDF's and ``q_pref`` is None.
    """
    key = str(name).lower()
    if key not in VEHICLES:
        raise UnknownRobotError(f"unknown robot {name!r}; known: {sorted(VEHICLES)}")
    vspec = VEHICLES[key]
    if isinstance(arm, ArmSpec):
        arm_spec, pin_model = arm, _build_with_arm(key, arm)
    else:
        arm_key = str(arm).lower()
        if arm_key not in ARMS:
            raise UnknownRobotError(f"unknown arm {arm!r}; known: {sorted(ARMS)}")
        arm_spec, pin_model = ARMS[arm_key], _parsed_model(key, arm_key)
    is_maris = arm_spec.name == "maris"
    if is_maris:
        limits = {"jlmin": MARIS_JLMIN, "jlmax": MARIS_JLMAX, "q0": vspec.q0_maris}
    else:
        limits = {}
    return UVMSModel(
        pin_model,
        name=key if is_maris else f"{key}-{arm_spec.name}",
        base_frame=arm_spec.base_frame,
        flange_frame=arm_spec.flange_frame,
        eTt=eTt,
        q_pref=arm_spec.q_pref,
        has_altitude_sensor=vspec.has_altitude_sensor,
        **limits,
    )
