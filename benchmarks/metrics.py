"""Per-run metrics of a trajectory: one flat, tidy dict per (scenario, solver).

Everything here reads the logged columns of :class:`scenarios.simulator.Trajectory` (the state
and the command ``ẏ`` computed at each step) and the scenario's criteria; nothing is re-run.

Definitions:

* **success**: every criterion of the scenario passes (same criteria for every solver) and the
  simulator did not stop the run (``stopped``: its state was no longer finite).
* **time to finish action** ``a``: the mission time at which ``a``'s trigger held (NaN if never).
* **final values**: each task's logged value (``value_<task>``: altitude, tilt, distance, …)
  at the last step at which the task belonged to
  the current action (``final_value_<task>``; for the last action, the end of the run).
* **clearance margin**: with a ``minimum_altitude`` task, the smallest ``clearance − h_min`` over
  the steps whose action contains that task, counted from the first step where the clearance
  reached ``h_min`` (a start below ``h_min`` is not a violation); if it never reached ``h_min``,
  ``max(clearance) − h_min`` (negative: how far short it stayed). ``min_clearance`` is the
  smallest true clearance over the whole run (landing goes to ~0 on purpose).
* **joint-limit margin**: the smallest distance of any joint to its limit (rad, < 0 = violated).
* **continuity**: ``max ‖ẏ(t+dt) − ẏ(t)‖∞`` over consecutive logged commands; ``jump_max`` over
  the whole run, ``jump_transition_max`` over the differences that end inside a transition
  window (``t_switch ≤ t < t_switch + T``; the first one is the switch itself) and
  ``jump_steady_max`` over all others; ``jump_max_at_s`` is the time of the largest one.
* **peak velocities**: ``max ‖v‖₂`` (m/s), ``max ‖ω‖₂`` (rad/s) of the vehicle command, and the
  largest joint rate ``max |q̇_i|`` (rad/s).
* **fallbacks**: levels, over the run, that the solver answered by a fallback
  (``Solution.fallbacks``).
* **time per control step** (µs): median, 95th percentile and maximum of the logged
  ``step_time`` (kinematics + task assembly + solve) and ``solve_time`` (solver calls only).
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
from hqp.scenarios import schema
from hqp.scenarios.criteria import succeeded

#: Shift of the shifted geometric mean of per-step times (µs), as qpbenchmark uses a shift.
SGM_SHIFT_US = 10.0


def slug(text: str) -> str:
    return re.sub(r"[^0-9A-Za-z]+", "_", str(text)).strip("_").lower() or "x"


def command_matrix(traj) -> np.ndarray:
    """The logged commands ``ẏ = [q̇; v; ω]``, one row per step."""
    return schema.command_matrix(traj.columns)


def switch_times(traj) -> list[float]:
    """Times at which a new action started (the mission's final completion is not a switch)."""
    times = list(traj.completed_at)
    if traj.complete and times:
        times = times[:-1]
    return times


def transition_mask(traj, scenario) -> np.ndarray:
    """True at the steps inside a transition window ``t_switch ≤ t < t_switch + T``."""
    t = traj.columns["t"]
    mask = np.zeros(t.size, dtype=bool)
    eps = 1e-9
    for ts in switch_times(traj):
        mask |= (t >= ts - eps) & (t - ts < scenario.transition_time - eps)
    return mask


def percentiles_us(x: np.ndarray) -> tuple[float, float, float]:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return (math.nan,) * 3
    return (
        float(np.median(x) * 1e6),
        float(np.percentile(x, 95) * 1e6),
        float(np.max(x) * 1e6),
    )


def shifted_geometric_mean(values, shift: float = SGM_SHIFT_US) -> float:
    """``exp(mean(log(v + shift))) − shift`` (qpbenchmark's aggregate of run times)."""
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if v.size == 0:
        return math.nan
    return float(np.exp(np.mean(np.log(v + shift))) - shift)


def _min_altitude_tasks(scenario) -> list[str]:
    return [n for n, (kind, _) in scenario.tasks.items() if kind == "minimum_altitude"]


def final_values(traj, scenario) -> dict:
    """``final_value_<task>``: the task's value at the last step its action was current."""
    cols = traj.columns
    action = cols["action"].astype(int)
    out = {}
    for name in scenario.tasks:
        e = cols.get(schema.task_value(name))
        if e is None or not e.size:
            continue
        member = np.array([name in a.tasks for a in scenario.actions])
        idx = np.flatnonzero(member[action] & np.isfinite(e))
        out[f"final_value_{name}"] = float(e[idx[-1]]) if idx.size else math.nan
    return out


def clearance_margin(traj, scenario) -> float:
    """See the module docstring (NaN when the scenario has no minimum-altitude task)."""
    cols = traj.columns
    clearance = cols["clearance"]
    margins = []
    for name in _min_altitude_tasks(scenario):
        h_min = float(traj.task_params.get(name, {}).get("h_min", 1.0))
        member = np.array([name in a.tasks for a in scenario.actions])
        in_action = member[cols["action"].astype(int)]
        c = clearance[in_action & np.isfinite(clearance)]
        if c.size == 0:
            continue
        reached = np.flatnonzero(c >= h_min)
        margins.append(
            float(np.min(c[reached[0] :]) - h_min) if reached.size else float(np.max(c) - h_min)
        )
    return min(margins) if margins else math.nan


def continuity(traj, scenario) -> dict:
    Y = command_matrix(traj)
    if Y.shape[0] < 2:
        nan = math.nan
        return {"jump_max": nan, "jump_max_at_s": nan, "jump_transition_max": nan,
                "jump_steady_max": nan}  # fmt: skip
    jumps = np.max(np.abs(np.diff(Y, axis=0)), axis=1)
    in_tr = transition_mask(traj, scenario)[1:]
    return {
        "jump_max": float(np.max(jumps)),
        "jump_max_at_s": float(traj.columns["t"][1 + int(np.argmax(jumps))]),
        "jump_transition_max": float(np.max(jumps[in_tr])) if in_tr.any() else math.nan,
        "jump_steady_max": float(np.max(jumps[~in_tr])) if (~in_tr).any() else math.nan,
    }


def run_metrics(traj, scenario) -> dict:
    """The tidy metrics of one run (criteria, actions, errors, margins, continuity, timing)."""
    cols = traj.columns
    row: dict = {}
    with warnings.catch_warnings():  # an all-NaN selection yields NaN, which fails the criterion
        warnings.simplefilter("ignore", RuntimeWarning)
        results = [c.evaluate(traj) for c in scenario.criteria]
    row["success"] = bool(results) and succeeded(traj, results)
    row["stopped"] = traj.stopped
    row["criteria_passed"] = f"{sum(r['passed'] for r in results)}/{len(results)}"
    for r in results:
        key = slug(r["name"])
        row[f"crit_{key}"] = r["value"]
        row[f"pass_{key}"] = r["passed"]
    row["steps"] = int(cols["t"].size)
    row["simulated_s"] = float(cols["t"][-1] + scenario.dt) if cols["t"].size else 0.0
    row["actions_completed"] = len(traj.completed_at)
    row["mission_complete"] = bool(traj.complete)
    row["time_to_complete_s"] = float(traj.completed_at[-1]) if traj.complete else math.nan
    for i, action in enumerate(scenario.actions):
        done = traj.completed_at[i] if i < len(traj.completed_at) else math.nan
        row[f"t_done_{slug(action.name)}"] = float(done)
    row.update(final_values(traj, scenario))
    clearance = cols["clearance"]
    finite = clearance[np.isfinite(clearance)]
    row["min_clearance"] = float(np.min(finite)) if finite.size else math.nan
    row["clearance_margin"] = clearance_margin(traj, scenario)
    jm = cols["joint_margin"]
    row["joint_margin"] = float(np.nanmin(jm)) if np.any(np.isfinite(jm)) else math.nan
    tilt = cols["tilt"]
    row["max_tilt"] = float(np.nanmax(tilt)) if np.any(np.isfinite(tilt)) else math.nan
    row.update(continuity(traj, scenario))
    Y = command_matrix(traj)
    n_arm = Y.shape[1] - 6
    if Y.shape[0]:
        row["peak_linear"] = float(np.max(np.linalg.norm(Y[:, n_arm : n_arm + 3], axis=1)))
        row["peak_angular"] = float(np.max(np.linalg.norm(Y[:, n_arm + 3 :], axis=1)))
        row["peak_joint"] = float(np.max(np.abs(Y[:, :n_arm]))) if n_arm else math.nan
    for prefix, column in (("step", "step_time"), ("solve", "solve_time")):
        med, p95, mx = percentiles_us(cols[column])
        row[f"{prefix}_median_us"], row[f"{prefix}_p95_us"], row[f"{prefix}_max_us"] = med, p95, mx
    row["kinematics_median_us"] = percentiles_us(cols["kinematics_time"])[0]
    row["task_median_us"] = percentiles_us(cols["task_time"])[0]
    qp = cols["qp_calls"]
    row["qp_calls_mean"] = float(np.nanmean(qp)) if qp.size else math.nan
    row["fallbacks"] = int(np.nansum(cols["fallbacks"])) if "fallbacks" in cols else 0
    return row


def hierarchy_size(steps) -> tuple[int, int]:
    """Largest ``(rows, levels)`` of the steps' defining hierarchies."""
    rows = levels = 0
    for s in steps:
        rows = max(rows, sum(t.m for level in s.levels for t in level))
        levels = max(levels, len(s.levels))
    return rows, levels
