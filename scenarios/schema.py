"""The trajectory schema: every logged column's name, unit and kind, defined once.

A run's log (:class:`hqp.scenarios.simulator.Trajectory`) holds one array per column, one entry
per control step; the row at ``t`` is the state at ``t`` and the command computed at ``t``
(docs/conventions.md). The simulator writes these columns, the criteria, the benchmark metrics,
the plots and the run outputs read them — all through the names and accessors below, never by
re-deriving a name from a string pattern.

Columns, in order (``n`` = arm joints, ``T`` = the scenario's tasks, in file order):

========================  =========  ==============================================================
name                      unit       meaning
========================  =========  ==============================================================
``t``                     s          mission time of the step
``x y z``                 m          vehicle origin in <w> (η₁)
``roll pitch yaw``        rad        vehicle attitude, ZYX Euler angles (η₂)
``q1 … qn``               rad        arm joint positions
``qdot1 … qdotn``         rad/s      commanded joint rates q̇
``vx vy vz``              m/s        commanded vehicle linear velocity v, in <v>
``wx wy wz``              rad/s      commanded vehicle angular velocity ω, in <v>
``dvx dvy dvz``           m/s        disturbance velocity in <w> (Q10; 0 otherwise)
``altitude``              m          the sensor's projected altitude (inf: no sensor or no hit)
``clearance``             m          true clearance ``z − z_floor`` below the vehicle origin
``tilt``                  rad        angle between the vehicle z axis and the world z axis
``action``                –          the current action (index in memory, name in files)
``tool_x tool_y tool_z``  m          tool origin in <w>
``manipulability``        1          the arm's manipulability measure
``joint_margin``          rad        smallest distance of a joint to its limit (< 0: violated)
``activation_<task>``     1          the task's total activation (mean over its rows), in [0, 1]
``value_<task>``          per task   the task's value: the quantity the task controls or bounds
                                     (altitude, tilt, manipulability, a distance, a margin; see
                                     :data:`TASK_VALUE_UNITS`), read by action triggers
``kinematics_time``       s          wall time of the kinematics of the step
``task_time``             s          wall time of task evaluation and level assembly
``solve_time``            s          wall time of the solver calls
``step_time``             s          kinematics + task assembly + solve
``qp_calls``              1          backend QPs solved in the step
``fallbacks``             1          levels the solver answered by a fallback (``Solution``)
========================  =========  ==============================================================
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass

import numpy as np

TIME = "t"
POSITION = ("x", "y", "z")
ATTITUDE = ("roll", "pitch", "yaw")
POSE = POSITION + ATTITUDE
VEHICLE_LINEAR = ("vx", "vy", "vz")
VEHICLE_ANGULAR = ("wx", "wy", "wz")
VEHICLE_RATES = VEHICLE_LINEAR + VEHICLE_ANGULAR
DISTURBANCE = ("dvx", "dvy", "dvz")
TOOL = ("tool_x", "tool_y", "tool_z")
ACTION = "action"
TIMINGS = ("kinematics_time", "task_time", "solve_time", "step_time")

#: Unit of each task type's logged value (``value_<task>``); see docs/tasks.md.
TASK_VALUE_UNITS = {
    "minimum_altitude": "m",
    "altitude": "m",
    "horizontal_attitude": "rad",
    "vehicle_position": "m",
    "tool_position": "m",
    "manipulability": "1",
    "alignment_to_target": "rad",
    "distance_to_target": "m",
    "vehicle_null_velocity": "1",
    "joint_limits": "rad",
    "preferred_arm_shape": "rad",
    "vehicle_velocity_constraint": "1",
}


@dataclass(frozen=True)
class Column:
    """One logged column: ``kind`` groups columns by what they describe."""

    name: str
    unit: str
    kind: str  # time, state, command, disturbance, sensor, tool, action, activation, task, timing
    description: str


def joint(k: int) -> str:
    """Column of joint ``k`` (1-based) position."""
    return f"q{k}"


def joint_rate(k: int) -> str:
    """Column of joint ``k`` (1-based) commanded rate."""
    return f"qdot{k}"


def activation(task: str) -> str:
    return f"activation_{task}"


def task_value(task: str) -> str:
    return f"value_{task}"


def joints(n_arm: int) -> list[str]:
    return [joint(k) for k in range(1, n_arm + 1)]


def joint_rates(n_arm: int) -> list[str]:
    return [joint_rate(k) for k in range(1, n_arm + 1)]


def command(n_arm: int) -> list[str]:
    """The command ``ẏ = [q̇; v; ω]`` in the solver's variable order."""
    return joint_rates(n_arm) + list(VEHICLE_RATES)


def arm_joints(columns: Mapping) -> int:
    """Number of arm joints logged in ``columns`` (``qdot1`` … ``qdotn``)."""
    n = 0
    while joint_rate(n + 1) in columns:
        n += 1
    return n


def tasks(columns: Mapping) -> list[str]:
    """Names of the tasks logged in ``columns`` (those with an activation column), in order."""
    prefix = activation("")
    return [k[len(prefix) :] for k in columns if k.startswith(prefix)]


def command_matrix(columns: Mapping[str, np.ndarray]) -> np.ndarray:
    """The logged commands as a ``(steps, n + 6)`` matrix."""
    names = command(arm_joints(columns))
    if columns[TIME].size == 0:
        return np.zeros((0, len(names)))
    return np.column_stack([columns[k] for k in names])


def stack(columns: Mapping[str, np.ndarray], names: Iterable[str]) -> np.ndarray:
    """Columns ``names`` side by side, ``(steps, len(names))``."""
    return np.column_stack([columns[k] for k in names])


def trajectory_columns(n_arm: int, task_kinds: Mapping[str, str]) -> list[Column]:
    """The schema of a run with ``n_arm`` joints and tasks ``name → type`` (in log order)."""
    c = Column
    out = [c(TIME, "s", "time", "mission time of the step")]
    out += [c(n, "m", "state", f"vehicle {n} in <w>") for n in POSITION]
    out += [c(n, "rad", "state", f"vehicle {n} (ZYX Euler)") for n in ATTITUDE]
    out += [c(joint(k), "rad", "state", f"joint {k} position") for k in range(1, n_arm + 1)]
    out += [c(joint_rate(k), "rad/s", "command", f"joint {k} rate") for k in range(1, n_arm + 1)]
    out += [c(n, "m/s", "command", "vehicle linear velocity in <v>") for n in VEHICLE_LINEAR]
    out += [c(n, "rad/s", "command", "vehicle angular velocity in <v>") for n in VEHICLE_ANGULAR]
    out += [c(n, "m/s", "disturbance", "disturbance velocity in <w>") for n in DISTURBANCE]
    out += [
        c("altitude", "m", "sensor", "projected altitude (inf: no sensor or no hit)"),
        c("clearance", "m", "state", "true clearance below the vehicle origin"),
        c("tilt", "rad", "state", "angle between vehicle z and world z"),
        c(ACTION, "", "action", "current action (name in files, index in memory)"),
    ]
    out += [c(n, "m", "tool", "tool origin in <w>") for n in TOOL]
    out += [
        c("manipulability", "1", "state", "arm manipulability measure"),
        c("joint_margin", "rad", "state", "smallest joint distance to a limit"),
    ]
    out += [c(activation(n), "1", "activation", f"total activation of {n}") for n in task_kinds]
    out += [
        c(task_value(n), TASK_VALUE_UNITS.get(kind, ""), "task", f"value of {n} ({kind})")
        for n, kind in task_kinds.items()
    ]
    out += [c(n, "s", "timing", f"wall time: {n.removesuffix('_time')}") for n in TIMINGS]
    out += [
        c("qp_calls", "1", "count", "backend QPs solved in the step"),
        c("fallbacks", "1", "count", "levels answered by a solver fallback"),
    ]
    return out


def names(schema: Iterable[Column]) -> list[str]:
    return [col.name for col in schema]


def to_dicts(schema: Iterable[Column]) -> list[dict]:
    """The schema as JSON-ready dictionaries (the sidecar of a written trajectory)."""
    return [asdict(col) for col in schema]


def from_dicts(rows: Iterable[Mapping]) -> list[Column]:
    return [Column(**{k: str(row[k]) for k in ("name", "unit", "kind", "description")})
            for row in rows]  # fmt: skip
