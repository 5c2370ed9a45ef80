"""robots: URDF models and kinematics of the UVMS (docs/conventions.md, docs/robots.md,
docs/scenes.md, docs/tasks.md).

>>> from hqp import robots
>>> model = robots.load("robust")                # or "dexrov"; arm="panda" / "xarm7"
>>> kin = model.kinematics(eta, model.q0)        # η = [x, y, z, roll, pitch, yaw]
>>> kin.tool_jacobian                            # 6 × nv, rows [ω_t; v_t] in <v>

Control order everywhere: ``ẏ = [q̇ (n_arm); v (3, in <v>); ω (3, in <v>)]``.
"""

from .builder import add_tool_frame, build_uvms, load_arm_model, load_vehicle_model, mount_arm
from .catalog import (
    ARMS,
    MARIS_JLMAX,
    MARIS_JLMIN,
    MARIS_Q_PREF,
    URDF_DIR,
    VEHICLES,
    ArmSpec,
    VehicleSpec,
    example_robot_data_file,
)
from .dh import MARIS_DH, DHRow, dh_forward, dh_to_urdf
from .errors import UnknownRobotError
from .integration import rpy_rates
from .kinematics import Kinematics, regularized_pinv
from .model import UVMSModel, load
from .scene import (
    PIPE_CENTER,
    PIPE_RADIUS,
    ROCK_CENTER,
    ROCK_RADIUS,
    AltitudeSensor,
    Bump,
    Seafloor,
)
from .transforms import homogeneous, matrix_to_rpy, pose_from_eta, rot, skew

__all__ = [
    "ARMS",
    "MARIS_DH",
    "MARIS_JLMAX",
    "MARIS_JLMIN",
    "MARIS_Q_PREF",
    "PIPE_CENTER",
    "PIPE_RADIUS",
    "ROCK_CENTER",
    "ROCK_RADIUS",
    "URDF_DIR",
    "VEHICLES",
    "AltitudeSensor",
    "ArmSpec",
    "Bump",
    "DHRow",
    "Kinematics",
    "Seafloor",
    "UVMSModel",
    "UnknownRobotError",
    "VehicleSpec",
    "add_tool_frame",
    "build_uvms",
    "dh_forward",
    "dh_to_urdf",
    "example_robot_data_file",
    "homogeneous",
    "load",
    "load_arm_model",
    "load_vehicle_model",
    "matrix_to_rpy",
    "mount_arm",
    "pose_from_eta",
    "regularized_pinv",
    "rot",
    "rpy_rates",
    "skew",
]
