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

The tasks live in :mod:`.task_base` (context, band, base class), :mod:`.tasks_vehicle`,
:mod:`.tasks_target` and :mod:`.tasks_arm`; this module is the catalogue a scenario file names
them from. Gains are in 1/s, distances in m, angles in rad; the defaults are docs/tasks.md's.
"""

from __future__ import annotations

from hqp.robots.transforms import rot

import hqp

from .task_base import (
    BAND_EPS,
    DIRECTION_EPS,
    E_Z,
    P_HORIZONTAL,
    Context,
    UVMSTask,
    banded_bound,
)
from .tasks_arm import JointLimits, Manipulability, PreferredArmShape, ToolPosition
from .tasks_target import AlignmentToTarget, DistanceToTarget
from .tasks_vehicle import (
    Altitude,
    HorizontalAttitude,
    MinimumAltitude,
    VehicleNullVelocity,
    VehiclePosition,
    VehicleVelocityConstraint,
)

__all__ = [
    "AlignmentToTarget",
    "Altitude",
    "BAND_EPS",
    "Context",
    "DIRECTION_EPS",
    "DistanceToTarget",
    "E_Z",
    "HorizontalAttitude",
    "JointLimits",
    "Manipulability",
    "MinimumAltitude",
    "P_HORIZONTAL",
    "PreferredArmShape",
    "TASK_TYPES",
    "ToolPosition",
    "UVMSTask",
    "VehicleNullVelocity",
    "VehiclePosition",
    "VehicleVelocityConstraint",
    "banded_bound",
    "make_task",
    "rot",
]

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
