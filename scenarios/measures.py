"""The metrics a success criterion reads: each a function ``(trajectory, criterion) -> float``.

A metric looks at the steps the criterion selects (its ``action``, ``after ≤ t < before``)
and, for task metrics, at the task's logged value (``value_<task>``, docs/outputs.md). Units
follow the quantity: m, rad, s, m/s, rad/s, or 1 for activations and manipulability.
:data:`METRICS` maps names (as written in scenario files, docs/scenario-format.md) to them;
:data:`SERIES` gives the per-step series behind the ``final_*`` metrics.
"""

from __future__ import annotations

import numpy as np

from . import schema


def _mask(traj, c) -> np.ndarray:
    cols = traj.columns
    mask = np.ones(cols["t"].size, dtype=bool)
    if c.action is not None:
        mask &= cols["action"] == traj.action_names.index(c.action)
    if c.after is not None:
        mask &= cols["t"] >= c.after
    if c.before is not None:
        mask &= cols["t"] < c.before
    return mask


def _select(traj, c, column: str) -> np.ndarray:
    values = traj.columns[column][_mask(traj, c)]
    return values if values.size else np.array([np.nan])


def _task_column(traj, c) -> str:
    return schema.task_value(str(c.task))


def final_error(traj, c):
    return _select(traj, c, _task_column(traj, c))[-1]


def max_error(traj, c):
    return np.nanmax(_select(traj, c, _task_column(traj, c)))


def min_error(traj, c):
    return np.nanmin(_select(traj, c, _task_column(traj, c)))


def final_clearance(traj, c):
    return _select(traj, c, "clearance")[-1]


def final_altitude(traj, c):
    return _select(traj, c, "altitude")[-1]


def clearance_margin_once_reached(traj, c):
    """min(clearance − h_min) from the first step where clearance ≥ h_min (−h_min if never)."""
    h_min = traj.task_params[c.task]["h_min"]
    clearance = _select(traj, c, "clearance")
    reached = np.flatnonzero(clearance >= h_min)
    return -h_min if reached.size == 0 else np.min(clearance[reached[0] :]) - h_min


def max_tilt(traj, c):
    return np.nanmax(_select(traj, c, "tilt"))


def final_tilt(traj, c):
    return _select(traj, c, "tilt")[-1]


def actions_completed(traj, c):
    return len(traj.completed_at)


def time_to_complete(traj, c):
    return traj.completed_at[-1] if traj.complete else np.inf


def max_vehicle_speed(traj, c):
    """Largest |component| of the commanded vehicle velocity [v; ω] (m/s, rad/s)."""
    m = _mask(traj, c)
    nu = np.column_stack([traj.columns[k][m] for k in ("vx", "vy", "vz", "wx", "wy", "wz")])
    return np.max(np.abs(nu)) if nu.size else np.nan


def joint_limit_margin(traj, c):
    """Smallest distance to a joint limit over the selection (rad); negative = violated."""
    return np.nanmin(_select(traj, c, "joint_margin"))


def min_manipulability(traj, c):
    return np.nanmin(_select(traj, c, "manipulability"))


def mean_manipulability(traj, c):
    return np.nanmean(_select(traj, c, "manipulability"))


def tool_position_spread(traj, c):
    """Largest distance of the tool (world) from its mean position over the selection (m)."""
    m = _mask(traj, c)
    p = np.column_stack([traj.columns[k][m] for k in ("tool_x", "tool_y", "tool_z")])
    return np.max(np.linalg.norm(p - p.mean(axis=0), axis=1)) if p.size else np.nan


def joint_travel(traj, c):
    """Largest change of any joint from its value at the selection's first step (rad)."""
    m = _mask(traj, c)
    names = schema.joints(schema.arm_joints(traj.columns))
    q = np.column_stack([traj.columns[k][m] for k in names])
    return np.max(np.abs(q - q[0])) if q.size else np.nan


def _vehicle_rotation(traj, i: int) -> np.ndarray:
    from hqp.robots.transforms import rot

    return rot(*(traj.columns[k][i] for k in ("roll", "pitch", "yaw")))


def final_attitude_error(traj, c):
    """Angle (rad) between the vehicle attitude at the selection's last step and the goal
    attitude of ``task`` (a vehicle_position task): ``arccos((tr(wRgᵀ wRv) − 1)/2)``."""
    from hqp.robots.transforms import rot

    idx = np.flatnonzero(_mask(traj, c))
    if idx.size == 0:
        return np.nan
    goal = np.asarray(traj.task_params[c.task]["goal"], float)
    R = rot(*goal[3:]).T @ _vehicle_rotation(traj, idx[-1])
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


def final_horizontal_error(traj, c):
    """Horizontal distance (m) of the vehicle at the selection's last step from ``task``'s goal
    (``goal`` of a vehicle_position task, ``target`` of a target task)."""
    idx = np.flatnonzero(_mask(traj, c))
    if idx.size == 0:
        return np.nan
    params = traj.task_params[c.task]
    goal = np.asarray(params["goal"] if "goal" in params else params["target"], float)
    p = np.array([traj.columns["x"][idx[-1]], traj.columns["y"][idx[-1]]])
    return float(np.linalg.norm(p - goal[:2]))


def _command(traj) -> np.ndarray:
    return schema.command_matrix(traj.columns)


def max_command_jump(traj, c):
    """Largest step-to-step change ``‖ẏ(t) − ẏ(t − dt)‖∞`` of the command over the selected
    steps (each step compared with the one before it, so the first step of an action counts)."""
    y = _command(traj)
    if y.shape[0] < 2:
        return np.nan
    jumps = np.r_[np.nan, np.max(np.abs(np.diff(y, axis=0)), axis=1)]
    values = jumps[_mask(traj, c)]
    return np.nanmax(values) if np.any(np.isfinite(values)) else np.nan


def max_vehicle_speed_settled(traj, c):
    """As :func:`max_vehicle_speed`, without the first ``transition_time`` seconds after each
    action switch (while the outgoing action is still phased out)."""
    cols = traj.columns
    m = _mask(traj, c)
    for t_switch in traj.completed_at:
        m &= ~((cols["t"] >= t_switch - 1e-9) & (cols["t"] < t_switch + traj.transition_time))
    nu = np.column_stack([cols[k][m] for k in ("vx", "vy", "vz", "wx", "wy", "wz")])
    return np.max(np.abs(nu)) if nu.size else np.nan


def vehicle_displacement(traj, c):
    """Largest distance (m) of the vehicle origin from its position at the selection's first
    step."""
    m = _mask(traj, c)
    p = np.column_stack([traj.columns[k][m] for k in ("x", "y", "z")])
    return np.max(np.linalg.norm(p - p[0], axis=1)) if p.size else np.nan


def max_joint_speed(traj, c):
    """Largest |q̇_i| of the commanded joint rates over the selection (rad/s)."""
    m = _mask(traj, c)
    qd = _command(traj)[m, :-6]
    return np.max(np.abs(qd)) if qd.size else np.nan


def _series(column_of):
    """A per-step series (t, value) over the criterion's selection, from a column name."""

    def series(traj, c):
        m = _mask(traj, c)
        return traj.columns["t"][m], traj.columns[column_of(traj, c)][m]

    return series


def _attitude_error_series(traj, c):
    from hqp.robots.transforms import rot

    idx = np.flatnonzero(_mask(traj, c))
    goal = rot(*np.asarray(traj.task_params[c.task]["goal"], float)[3:])
    values = np.array(
        [
            np.arccos(np.clip((np.trace(goal.T @ _vehicle_rotation(traj, i)) - 1.0) / 2.0, -1, 1))
            for i in idx
        ]
    )
    return traj.columns["t"][idx], values


def _horizontal_error_series(traj, c):
    m = _mask(traj, c)
    params = traj.task_params[c.task]
    goal = np.asarray(params["goal"] if "goal" in params else params["target"], float)
    p = np.column_stack([traj.columns["x"][m], traj.columns["y"][m]])
    return traj.columns["t"][m], np.linalg.norm(p - goal[:2], axis=1)


#: Per-step series behind the ``final_*`` metrics (the metric is the series' last value).
SERIES = {
    "final_error": _series(_task_column),
    "final_clearance": _series(lambda traj, c: "clearance"),
    "final_altitude": _series(lambda traj, c: "altitude"),
    "final_tilt": _series(lambda traj, c: "tilt"),
    "final_attitude_error": _attitude_error_series,
    "final_horizontal_error": _horizontal_error_series,
}


def max_activation(traj, c):
    """Largest total activation (mean over rows) of ``task`` over the selection."""
    return np.nanmax(_select(traj, c, schema.activation(c.task)))


def min_activation(traj, c):
    """Smallest total activation (mean over rows) of ``task`` over the selection."""
    return np.nanmin(_select(traj, c, schema.activation(c.task)))


def vertical_rise(traj, c):
    """Vehicle height gained (m) from the selection's first step to its last (world z up)."""
    z = _select(traj, c, "z")
    return z[-1] - z[0]


def horizontal_displacement(traj, c):
    """Largest horizontal distance (m) of the vehicle from its position at the selection's
    first step."""
    m = _mask(traj, c)
    p = np.column_stack([traj.columns["x"][m], traj.columns["y"][m]])
    return np.max(np.linalg.norm(p - p[0], axis=1)) if p.size else np.nan


def error_decrease(traj, c):
    """How much ``task``'s error fell over the selection: first value minus last."""
    e = _select(traj, c, _task_column(traj, c))
    return e[0] - e[-1]


def max_altitude_error(traj, c):
    """Largest |sensed altitude − true vertical clearance| (m) where the sensor has a hit."""
    a, h = _select(traj, c, "altitude"), _select(traj, c, "clearance")
    ok = np.isfinite(a) & np.isfinite(h)
    return np.max(np.abs(a[ok] - h[ok])) if ok.any() else np.nan


def tool_spread_share_along_disturbance(traj, c):
    """Share (0–1) of the tool position's variance over the selection that lies along the
    disturbance direction (the principal direction of the logged world disturbance)."""
    m = _mask(traj, c)
    d = np.column_stack([traj.columns[k][m] for k in ("dvx", "dvy", "dvz")])
    p = np.column_stack([traj.columns[k][m] for k in ("tool_x", "tool_y", "tool_z")])
    if p.shape[0] < 2 or not np.any(d):
        return np.nan
    axis = np.linalg.svd(d, full_matrices=False)[2][0]
    centred = p - p.mean(axis=0)
    total = np.sum(centred**2)
    return float(np.sum((centred @ axis) ** 2) / total) if total > 0 else np.nan


METRICS = {
    f.__name__: f
    for f in (
        final_error,
        max_error,
        min_error,
        final_clearance,
        final_altitude,
        clearance_margin_once_reached,
        max_tilt,
        final_tilt,
        actions_completed,
        time_to_complete,
        max_vehicle_speed,
        joint_limit_margin,
        min_manipulability,
        mean_manipulability,
        tool_position_spread,
        joint_travel,
        final_attitude_error,
        final_horizontal_error,
        max_command_jump,
        max_vehicle_speed_settled,
        vehicle_displacement,
        max_joint_speed,
        max_activation,
        min_activation,
        vertical_rise,
        horizontal_displacement,
        error_decrease,
        max_altitude_error,
        tool_spread_share_along_disturbance,
    )
}
