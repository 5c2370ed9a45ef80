"""Figures of a run (the seed report's time plots) and side-by-side comparisons of solvers.

:func:`plot_run` writes one PNG per topic for one trajectory; :func:`plot_comparison` puts the
same time plots of several solvers next to each other (one column per solver, shared y axes per
row). Every time plot shades the span of each action and hatches the transition windows, so a
switch is visible at a glance. Matplotlib runs on the Agg backend: no screen is needed.
"""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from . import schema  # noqa: E402

#: Background colours of the actions (cycled), light enough to keep lines readable.
ACTION_COLOURS = ("#e8f0fb", "#fdf1e3", "#e9f6ea", "#f7e8f3", "#f0f0f0", "#fbf8dc")
#: Line colours of 3-vectors (x, y, z), as in the seed report's plots.
XYZ = ("tab:blue", "tab:orange", "tab:green")
ALTITUDE_TASKS = ("minimum_altitude", "altitude")
DPI = 110


def slug(label: str) -> str:
    """File-name-safe version of a solver label (``cascade:osqp`` → ``cascade-osqp``)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", str(label)).strip("-") or "run"


# -- data helpers --------------------------------------------------------------------------------
def _col(traj, name) -> np.ndarray | None:
    values = traj.columns.get(name)
    if values is None:
        return None
    values = np.asarray(values, dtype=float)
    return np.where(np.isfinite(values), values, np.nan)


def _n_arm(traj) -> int:
    return schema.arm_joints(traj.columns)


def _arm_moves(traj, tol: float = 1e-9) -> bool:
    """Whether any joint rate exceeds ``tol`` (exercises without arm tasks leave it at rest)."""
    columns = traj.columns
    rates = [
        np.nanmax(np.abs(columns[name]), initial=0.0) for name in schema.joint_rates(_n_arm(traj))
    ]
    return bool(rates) and max(rates) > tol


def _task_names(traj) -> list[str]:
    return schema.tasks(traj.columns)


def _task_kinds(scenario) -> dict[str, str]:
    return {name: kind for name, (kind, _) in scenario.tasks.items()}


def _tasks_of_kind(scenario, kinds) -> list[str]:
    return [n for n, k in _task_kinds(scenario).items() if k in kinds]


def _h_min_values(traj, scenario) -> list[tuple[str, float]]:
    out = []
    for name in _tasks_of_kind(scenario, ("minimum_altitude",)):
        params = traj.task_params.get(name, {})
        h = params.get("h_min", scenario.tasks[name][1].get("h_min", 1.0))
        out.append((name, float(h)))
    return out


def _tool_goal(scenario) -> np.ndarray | None:
    for _, (kind, params) in scenario.tasks.items():
        if kind == "tool_position" and "goal_position" in params:
            return np.asarray(params["goal_position"], dtype=float)
    return None


def _has_altitude(traj, scenario) -> bool:
    alt = _col(traj, "altitude")
    return bool(_tasks_of_kind(scenario, ALTITUDE_TASKS)) or (
        alt is not None and bool(np.any(np.isfinite(alt)))
    )


def _action_spans(traj) -> list[tuple[int, float, float]]:
    """``(action index, t_start, t_end)`` of each contiguous run of the ``action`` column."""
    t = traj.columns["t"]
    action = traj.columns["action"]
    if t.size == 0:
        return []
    dt = float(t[1] - t[0]) if t.size > 1 else 0.005
    spans, start = [], 0
    for i in range(1, t.size + 1):
        if i == t.size or action[i] != action[start]:
            spans.append((int(action[start]), float(t[start]), float(t[i - 1] + dt)))
            start = i
    return spans


def _transition_windows(traj, scenario) -> list[tuple[float, float]]:
    """Windows ``[t_switch, t_switch + T)`` of the action switches (not the mission end)."""
    switches = list(traj.completed_at)
    if traj.complete and switches:
        switches = switches[:-1]
    T = scenario.transition_time
    t_end = float(traj.columns["t"][-1]) if traj.columns["t"].size else 0.0
    return [(ts, min(ts + T, t_end)) for ts in switches if ts <= t_end]


def _shade(ax, traj, scenario, label_actions=False) -> None:
    names = traj.action_names
    for index, t0, t1 in _action_spans(traj):
        ax.axvspan(t0, t1, color=ACTION_COLOURS[index % len(ACTION_COLOURS)], zorder=0, lw=0)
        if label_actions and 0 <= index < len(names):
            ax.text(
                (t0 + t1) / 2,
                1.0,
                names[index],
                transform=ax.get_xaxis_transform(),
                ha="center",
                va="bottom",
                fontsize=8,
                color="0.3",
                clip_on=False,
            )
    for t0, t1 in _transition_windows(traj, scenario):
        ax.axvspan(t0, t1, facecolor="none", edgecolor="0.75", hatch="//", lw=0, zorder=0.5)


def _action_legend(traj, scenario) -> list:
    used = sorted({i for i, _, _ in _action_spans(traj)})
    handles = [
        Patch(
            facecolor=ACTION_COLOURS[i % len(ACTION_COLOURS)],
            edgecolor="0.7",
            label=traj.action_names[i] if i < len(traj.action_names) else f"action {i}",
        )
        for i in used
    ]
    if _transition_windows(traj, scenario):
        handles.append(Patch(facecolor="none", edgecolor="0.6", hatch="//", label="transition"))
    return handles


def _finish(fig, path: Path) -> Path:
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


# -- panels (shared by plot_run and plot_comparison) ---------------------------------------------
def _panel_linear(ax, traj, scenario):
    t = traj.columns["t"]
    for name, c, lab in zip(("vx", "vy", "vz"), XYZ, ("$v_x$", "$v_y$", "$v_z$"), strict=True):
        ax.plot(t, _col(traj, name), color=c, label=lab, lw=1.2)
    ax.set_ylabel("vehicle linear\nvelocity (m/s)")


def _panel_angular(ax, traj, scenario):
    t = traj.columns["t"]
    labels = (r"$\omega_x$", r"$\omega_y$", r"$\omega_z$")
    for name, c, lab in zip(("wx", "wy", "wz"), XYZ, labels, strict=True):
        ax.plot(t, _col(traj, name), color=c, label=lab, lw=1.2)
    ax.set_ylabel("vehicle angular\nvelocity (rad/s)")


def _panel_joints(ax, traj, scenario):
    t = traj.columns["t"]
    cmap = plt.get_cmap("tab10")
    for k, name in enumerate(schema.joint_rates(_n_arm(traj))):
        ax.plot(t, _col(traj, name), color=cmap(k), label=rf"$\dot q_{k + 1}$", lw=1.0)
    ax.set_ylabel("arm joint\nvelocity (rad/s)")


def _panel_tool_relative(ax, traj, scenario):
    """Tool position (world) relative to its goal, or to its start when there is no goal."""
    t = traj.columns["t"]
    p = np.column_stack([_col(traj, f"tool_{a}") for a in "xyz"])
    goal = _tool_goal(scenario)
    ref = goal if goal is not None else (p[0] if len(p) else np.zeros(3))
    for k, (a, c) in enumerate(zip("xyz", XYZ, strict=True)):
        ax.plot(t, p[:, k] - ref[k], color=c, label=f"${a}$", lw=1.2)
    ax.axhline(0.0, color="0.4", lw=0.6, ls=":")
    ax.set_ylabel("tool − goal (m)" if goal is not None else "tool − start (m)")


def _panel_altitude(ax, traj, scenario):
    t = traj.columns["t"]
    ax.plot(t, _col(traj, "altitude"), color="tab:blue", label="altitude (sensor)", lw=1.2)
    ax.plot(t, _col(traj, "clearance"), color="tab:red", label="true clearance", lw=1.2, ls="--")
    for name, h in _h_min_values(traj, scenario):
        ax.axhline(h, color="k", lw=0.9, ls=":", label=f"$h_{{min}}$ = {h:g} m ({name})")
    ax.set_ylabel("altitude (m)")


def _panel_activations(ax, traj, scenario):
    t = traj.columns["t"]
    cmap = plt.get_cmap("tab10")
    for k, name in enumerate(_task_names(traj)):
        ax.plot(t, _col(traj, schema.activation(name)), color=cmap(k % 10), label=name, lw=1.2)
    ax.set_ylim(-0.05, 1.1)
    ax.set_ylabel("activation")


def _panel_manipulability(ax, traj, scenario):
    t = traj.columns["t"]
    ax.plot(t, _col(traj, "manipulability"), color="tab:purple", label="manipulability", lw=1.2)
    ax.ticklabel_format(axis="y", useOffset=False)
    ax.set_ylabel("manipulability")


def _panel_errors(ax, traj, scenario):
    t = traj.columns["t"]
    cmap = plt.get_cmap("tab10")
    for k, name in enumerate(_task_names(traj)):
        e = _col(traj, schema.task_value(name))
        if e is None or not np.any(np.isfinite(e)):
            continue
        ax.plot(t, np.abs(e), color=cmap(k % 10), label=name, lw=1.2)
    ax.set_yscale("symlog", linthresh=1e-3)
    ax.set_ylabel("task value |v|")


def _panel_position(ax, traj, scenario):
    t = traj.columns["t"]
    for name, c in zip("xyz", XYZ, strict=True):
        ax.plot(t, _col(traj, name), color=c, label=name, lw=1.2)
    ax.set_ylabel("vehicle position (m)")


def _panel_attitude(ax, traj, scenario):
    t = traj.columns["t"]
    for name, c in zip(("roll", "pitch", "yaw"), XYZ, strict=True):
        ax.plot(t, _col(traj, name), color=c, label=name, lw=1.2)
    ax.plot(t, _col(traj, "tilt"), color="k", label="tilt", lw=0.9, ls="--")
    ax.set_ylabel("vehicle attitude (rad)")


def _decorate(ax, traj, scenario, legend=True, label_actions=False, outside=False):
    _shade(ax, traj, scenario, label_actions=label_actions)
    ax.grid(True, lw=0.4, alpha=0.6)
    ax.margins(x=0)
    if legend:
        handles, _ = ax.get_legend_handles_labels()
        if not handles:
            return
        if outside:
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
        else:
            ax.legend(fontsize=7, loc="best", ncol=min(4, len(handles)), framealpha=0.8)


# -- public API ----------------------------------------------------------------------------------
def _tool_figure(traj, scenario, title, path, legend) -> Path:
    """Tool position in <w> (seed figure 4a): one axis per coordinate, the goal dashed."""
    fig, axes = plt.subplots(3, 1, figsize=(9, 6.5), sharex=True)
    goal = _tool_goal(scenario)
    for k, (name, c) in enumerate(zip(schema.TOOL, XYZ, strict=True)):
        ax, a = axes[k], "xyz"[k]
        ax.plot(traj.columns[schema.TIME], _col(traj, name), color=c, lw=1.3, label=f"tool {a}")
        if goal is not None:
            ax.axhline(goal[k], color="k", ls="--", lw=0.9, label=f"goal {a}")
        ax.set_ylabel(f"${a}$ (m)")
        _decorate(ax, traj, scenario, label_actions=k == 0)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"{title}\ntool position in <w>", fontsize=10)
    fig.legend(handles=legend, loc="lower center", ncol=len(legend), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return _finish(fig, path)


def _run_figures(traj, scenario) -> list[tuple[str, list]]:
    """``(figure name, panels)`` of the stacked time plots of one run (see :func:`plot_run`)."""
    figures = [("velocities", [_panel_linear, _panel_angular])]  # the seed's figures 1, 4b, 4c
    if _n_arm(traj):
        figures[0][1].append(_panel_joints)
    figures.append(("tool", []))  # its own layout: _tool_figure
    if _has_altitude(traj, scenario):
        figures.append(("altitude", [_panel_altitude]))
    figures.append(("activations", [_panel_activations]))
    manip = _col(traj, "manipulability")
    if manip is not None and np.any(np.isfinite(manip)):
        figures.append(("manipulability", [_panel_manipulability]))
    figures.append(("errors", [_panel_errors]))
    figures.append(("pose", [_panel_position, _panel_attitude]))
    return figures


def plot_run(traj, scenario, out_dir, label: str = "run") -> list[Path]:
    """Write the run's figures into ``out_dir`` as ``<figure>_<label>.png``; return the paths.

    Figures: ``velocities`` (vehicle linear, angular, arm joint rates), ``tool`` (tool position
    in <w>, with the goal when there is a tool task), ``altitude`` (sensor altitude and true
    clearance vs h_min, when the scenario has an altitude task or the robot a sensor),
    ``activations`` (task activations over the action phases), ``manipulability``, ``errors``
    (task values, log scale) and ``pose`` (vehicle position and attitude).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    tag = slug(label)
    title = f"{scenario.title or scenario.name} — {label}"
    paths: list[Path] = []
    if traj.columns[schema.TIME].size == 0:
        return paths
    legend = _action_legend(traj, scenario)
    for name, panels in _run_figures(traj, scenario):
        path = out_dir / f"{name}_{tag}.png"
        if name == "tool":
            paths.append(_tool_figure(traj, scenario, title, path, legend))
        else:
            paths.append(_stack(panels, traj, scenario, title, path, legend))
    return paths


def _stack(panels, traj, scenario, title, path, legend) -> Path:
    height = 2.6 * len(panels) + 1.0
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, height), sharex=True, squeeze=False)
    for k, panel in enumerate(panels):
        ax = axes[k, 0]
        panel(ax, traj, scenario)
        many = panel in (_panel_activations, _panel_errors)  # long legends go to the right
        _decorate(ax, traj, scenario, label_actions=k == 0, outside=many)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(title, fontsize=10)
    if legend:
        fig.legend(handles=legend, loc="lower center", ncol=len(legend), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.045 * 3 / max(3, len(panels) + 1), 1, 1))
    return _finish(fig, path)


def comparison_panels(trajs: dict, scenario) -> list:
    """The rows of :func:`plot_comparison` for these trajectories."""
    any_traj = next(iter(trajs.values()))
    arm = any(_arm_moves(tr) for tr in trajs.values())
    rows = [_panel_linear, _panel_angular]
    if arm:
        rows.append(_panel_joints)
    rows.append(_panel_tool_relative)
    if _has_altitude(any_traj, scenario):
        rows.append(_panel_altitude)
    rows.append(_panel_activations)
    manip = _col(any_traj, "manipulability")
    if arm and manip is not None and np.any(np.isfinite(manip)):
        rows.append(_panel_manipulability)
    return rows


def plot_comparison(trajs: dict, scenario, out_path) -> Path | None:
    """The time plots of several solvers side by side: one column per solver (dict order).

    Rows: vehicle linear and angular velocity, arm joint rates, tool position relative to its
    goal, altitude and clearance (when relevant), activations, manipulability. Each row shares
    its y axis across solvers, so magnitudes compare directly. Returns the path (``None`` when
    there is nothing to plot).
    """
    trajs = {k: v for k, v in trajs.items() if v is not None and v.columns["t"].size}
    if not trajs:
        return None
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    rows = comparison_panels(trajs, scenario)
    ncol = len(trajs)
    fig, axes = plt.subplots(
        len(rows),
        ncol,
        figsize=(4.6 * ncol + 0.8, 1.9 * len(rows) + 1.2),
        sharex="col",
        sharey="row",
        squeeze=False,
    )
    t_max = max(float(tr.columns["t"][-1]) for tr in trajs.values())
    for j, (label, traj) in enumerate(trajs.items()):
        for i, panel in enumerate(rows):
            ax = axes[i, j]
            panel(ax, traj, scenario)
            if j > 0:
                ax.set_ylabel("")
            _decorate(ax, traj, scenario, legend=j == ncol - 1, label_actions=i == 0, outside=True)
            ax.set_xlim(0, t_max)
        status = "complete" if traj.complete else "incomplete"
        axes[0, j].set_title(f"{label} ({status})", fontsize=10, pad=14)
        axes[-1, j].set_xlabel("time (s)")
    legend = _action_legend(next(iter(trajs.values())), scenario)
    fig.suptitle(scenario.title or scenario.name, fontsize=11)
    if legend:
        fig.legend(handles=legend, loc="lower center", ncol=len(legend), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return _finish(fig, out_path)
