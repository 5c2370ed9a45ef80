"""Scenario files: one YAML file per exercise, validated into a :class:`Scenario`.

A scenario states the robot, the start state, the task catalogue entries it uses (with
parameters), the unified hierarchy (priority order, a nested list shares a level), the actions
and their triggers, the disturbance of the coordination scheme, the duration and the criteria
that decide success. Any problem raises :class:`ScenarioError` naming the file and the key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

import hqp
from hqp.validation import real_array

from .criteria import METRICS, Criterion
from .mission import Action, Condition
from .tasks import TASK_TYPES

#: Metrics that read one task (``task:`` required), with the task parameters each one reads
#: (the task's type must have one of them).
TASK_METRICS: dict[str, tuple[str, ...]] = {
    "final_error": (),
    "max_error": (),
    "min_error": (),
    "clearance_margin_once_reached": ("h_min",),
    "final_attitude_error": ("goal",),
    "final_horizontal_error": ("goal", "target"),
}

#: Integration methods of the vehicle pose (docs/conventions.md).
INTEGRATIONS = ("euler-rpy", "se3")

#: Folder of the shipped scenario files.
SCENARIO_DIR = Path(str(resources.files(__package__)))

REQUIRED = ("name", "robot", "duration", "start", "tasks", "hierarchy", "actions", "criteria")
OPTIONAL = (
    "title",
    "description",
    "arm",
    "dt",
    "quick_duration",
    "transition_time",
    "coordination",
    "integration",
    "plots",
    "sweep",  # Monte-Carlo variations for `hqp sweep`, validated by hqp.bench.sampling
)


class ScenarioError(hqp.HqpError, ValueError):
    """A scenario file is malformed (message: ``file: key: problem``)."""


@dataclass
class Coordination:
    """Parallel arm–vehicle coordination (Q10) with a sinusoidal world-frame disturbance."""

    amplitude: float = 0.0  # m/s
    frequency: float = 0.2  # Hz
    direction: np.ndarray = field(default_factory=lambda: np.array([1.0, 1.0, 0.0]) / np.sqrt(2))

    def velocity(self, t: float) -> np.ndarray:
        """Disturbance linear velocity in <w> at time t."""
        return self.amplitude * np.sin(2 * np.pi * self.frequency * t) * self.direction


@dataclass
class Scenario:
    name: str
    path: Path
    robot: str
    arm: str | None
    duration: float
    quick_duration: float
    dt: float
    eta0: np.ndarray
    q0: np.ndarray | None
    tasks: dict[str, tuple[str, dict]]  # name -> (type, params)
    hierarchy: list[list[str]]
    actions: list[Action]
    transition_time: float
    criteria: list[Criterion]
    coordination: Coordination | None = None
    integration: str = "euler-rpy"
    title: str = ""
    description: str = ""
    plots: dict = field(default_factory=dict)
    sweep: dict = field(default_factory=dict)


def scenario_names() -> list[str]:
    """Names of the shipped scenarios, sorted."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def load(name_or_path: str | Path) -> Scenario:
    """Load a shipped scenario by name, or any scenario file by path."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = SCENARIO_DIR / f"{name_or_path}.yaml"
        if not path.exists():
            raise ScenarioError(
                f"unknown scenario {name_or_path!r}; shipped: {', '.join(scenario_names())}"
            )
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read the file ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ScenarioError(f"{path}: {where}cannot read YAML ({problem})") from None
    return parse(data, path)


def parse(data, path: str | Path = "<scenario>") -> Scenario:
    """Validate the parsed YAML ``data`` (a dict) of the file ``path`` (used in error messages)
    into a :class:`Scenario`."""
    path = Path(path)
    err = _Errors(path)
    if not isinstance(data, dict):
        raise err("(top level)", "must be a mapping")
    for key in REQUIRED:
        if key not in data:
            raise err(key, "missing required field")
    unknown = set(data) - set(REQUIRED) - set(OPTIONAL)
    if unknown:
        raise err(sorted(unknown)[0], f"unknown field (allowed: {', '.join(REQUIRED + OPTIONAL)})")
    tasks = _tasks(err, data["tasks"])
    hierarchy = _hierarchy(err, data["hierarchy"], tasks)
    duration = _positive(err, "duration", data["duration"])
    start = data["start"]
    if not isinstance(start, dict) or "eta" not in start:
        raise err("start", "must be a mapping with 'eta' (and optionally 'q')")
    unknown_start = set(start) - {"eta", "q"}
    if unknown_start:
        raise err(f"start.{sorted(unknown_start)[0]}", "unknown field (allowed: eta, q)")
    robot, arm = _robot(err, data["robot"], data.get("arm"))
    actions = _actions(err, data["actions"], tasks)
    return Scenario(
        name=str(data["name"]),
        path=path,
        robot=robot,
        arm=arm,
        duration=duration,
        quick_duration=_positive(
            err, "quick_duration", data.get("quick_duration", min(duration, 3.0))
        ),
        dt=_positive(err, "dt", data.get("dt", 0.005)),
        eta0=_vector(err, "start.eta", start["eta"], 6),
        q0=None if start.get("q") is None else _vector(err, "start.q", start["q"], None),
        tasks=tasks,
        hierarchy=hierarchy,
        actions=actions,
        transition_time=_positive(err, "transition_time", data.get("transition_time", 1.0)),
        criteria=_criteria(err, data["criteria"], tasks, [a.name for a in actions]),
        coordination=_coordination(err, data.get("coordination")),
        integration=_choice(err, "integration", data.get("integration", "euler-rpy"), INTEGRATIONS),
        title=str(data.get("title", "")),
        description=str(data.get("description", "")),
        plots=data.get("plots") or {},
        sweep=data.get("sweep") or {},
    )


class _Errors:
    def __init__(self, path: Path):
        self.path = path

    def __call__(self, key: str, problem: str) -> ScenarioError:
        return ScenarioError(f"{self.path.name}: {key}: {problem}")


def _positive(err, key, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise err(key, f"must be a number, got {value!r}") from None
    if not (np.isfinite(v) and v > 0):
        raise err(key, f"must be a positive finite number, got {value!r}")
    return v


def _vector(err, key, value, size) -> np.ndarray:
    try:
        v = real_array("", value)
    except hqp.HqpError:
        raise err(key, f"must be a list of numbers, got {value!r}") from None
    if v.ndim != 1 or (size is not None and v.size != size):
        raise err(key, f"must have {size} numbers, got {np.size(v)}")
    if not np.all(np.isfinite(v)):
        raise err(key, "contains NaN or Inf")
    return v


def _tasks(err, spec) -> dict[str, tuple[str, dict]]:
    if not isinstance(spec, dict) or not spec:
        raise err("tasks", "must be a non-empty mapping name -> {type: ..., params}")
    tasks = {}
    for name, entry in spec.items():
        key = f"tasks.{name}"
        if not isinstance(entry, dict) or "type" not in entry:
            raise err(key, "must be a mapping with a 'type'")
        params = dict(entry)
        kind = params.pop("type")
        if kind not in TASK_TYPES:
            raise err(
                f"{key}.type", f"unknown task {kind!r}; known: {', '.join(sorted(TASK_TYPES))}"
            )
        allowed = TASK_TYPES[kind].defaults
        for p, value in params.items():
            if p not in allowed:
                raise err(
                    f"{key}.{p}", f"unknown parameter for {kind} (allowed: {', '.join(allowed)})"
                )
            default = allowed[p]
            if isinstance(default, list):
                _vector(err, f"{key}.{p}", value, len(default))
            elif isinstance(default, float):
                _number(err, f"{key}.{p}", value)
        tasks[str(name)] = (kind, params)
    return tasks


def _choice(err, key, value, allowed) -> str:
    if value not in allowed:
        raise err(key, f"must be one of {', '.join(allowed)}, got {value!r}")
    return str(value)


def _robot(err, robot, arm) -> tuple[str, str | None]:
    """The vehicle and arm names, checked against the robot catalogue (docs/robots.md)."""
    from hqp.robots.catalog import ARMS, VEHICLES  # pinocchio: only when a file is parsed

    if str(robot).lower() not in VEHICLES:
        raise err("robot", f"unknown robot {robot!r}; known: {', '.join(sorted(VEHICLES))}")
    if arm is not None and str(arm).lower() not in ARMS:
        raise err("arm", f"unknown arm {arm!r}; known: {', '.join(sorted(ARMS))}")
    return str(robot).lower(), None if arm is None else str(arm).lower()


def _number(err, key, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise err(key, f"must be a number, got {value!r}")
    return float(value)


def _hierarchy(err, spec, tasks) -> list[list[str]]:
    if not isinstance(spec, list) or not spec:
        raise err("hierarchy", "must be a non-empty list of task names (highest priority first)")
    levels = [entry if isinstance(entry, list) else [entry] for entry in spec]
    seen = set()
    for k, level in enumerate(levels):
        for name in level:
            if name not in tasks:
                raise err(f"hierarchy[{k}]", f"unknown task {name!r} (not under 'tasks')")
            if name in seen:
                raise err(f"hierarchy[{k}]", f"task {name!r} appears twice")
            seen.add(name)
    return levels


def _actions(err, spec, tasks) -> list[Action]:
    if not isinstance(spec, list) or not spec:
        raise err("actions", "must be a non-empty list")
    actions: list[Action] = []
    for i, entry in enumerate(spec):
        key = f"actions[{i}]"
        if not isinstance(entry, dict) or "name" not in entry or "tasks" not in entry:
            raise err(key, "must be a mapping with 'name' and 'tasks'")
        names = entry["tasks"]
        if not isinstance(names, list) or not names:
            raise err(f"{key}.tasks", "must be a non-empty list of task names")
        for name in names:
            if name not in tasks:
                raise err(f"{key}.tasks", f"unknown task {name!r}")
        if str(entry["name"]) in {a.name for a in actions}:
            raise err(f"{key}.name", f"action {entry['name']!r} appears twice")
        extra = set(entry) - {"name", "tasks", "until"}
        if extra:
            raise err(f"{key}.{sorted(extra)[0]}", "unknown field (allowed: name, tasks, until)")
        until = entry.get("until") or []
        until = until if isinstance(until, list) else [until]
        conditions = []
        for j, c in enumerate(until):
            ckey = f"{key}.until[{j}]"
            if not isinstance(c, dict) or not set(c) <= {"task", "below", "above", "time"}:
                raise err(ckey, "must be a mapping of task/below/above/time")
            if "task" in c and c["task"] not in tasks:
                raise err(f"{ckey}.task", f"unknown task {c['task']!r}")
            if "task" in c and c["task"] not in names:
                # a trigger reads the error of a task the action evaluates (docs/missions.md)
                raise err(
                    f"{ckey}.task",
                    f"task {c['task']!r} is not in this action (its tasks: {', '.join(names)})",
                )
            if "task" in c and not ({"below", "above"} & set(c)):
                raise err(ckey, "a task condition needs 'below' or 'above'")
            if "task" not in c and ({"below", "above"} & set(c)):
                raise err(ckey, "'below'/'above' need a 'task'")
            for bound in ("below", "above"):
                if bound in c:
                    _number(err, f"{ckey}.{bound}", c[bound])
            if "time" in c:
                _positive(err, f"{ckey}.time", c["time"])
            conditions.append(Condition(**c))
        actions.append(Action(str(entry["name"]), tuple(entry["tasks"]), tuple(conditions)))
    return actions


def _criteria(err, spec, tasks, action_names: list[str]) -> list[Criterion]:
    if not isinstance(spec, list) or not spec:
        raise err("criteria", "must be a non-empty list")
    out = []
    for i, entry in enumerate(spec):
        key = f"criteria[{i}]"
        if not isinstance(entry, dict) or "metric" not in entry:
            raise err(key, "must be a mapping with 'metric'")
        if entry["metric"] not in METRICS:
            raise err(
                f"{key}.metric", f"unknown metric {entry['metric']!r}; known: {', '.join(METRICS)}"
            )
        ops = [op for op in ("below", "above") if op in entry]
        if len(ops) != 1:
            raise err(key, "needs exactly one of 'below' or 'above'")
        if "task" in entry and entry["task"] not in tasks:
            raise err(f"{key}.task", f"unknown task {entry['task']!r}")
        needs = TASK_METRICS.get(entry["metric"])
        if needs is not None and "task" not in entry:
            raise err(key, f"metric {entry['metric']} needs a 'task'")
        if needs and "task" in entry:
            kind = tasks[entry["task"]][0]
            if not set(needs) & set(TASK_TYPES[kind].defaults):
                raise err(
                    f"{key}.task",
                    f"metric {entry['metric']} needs a task with {' or '.join(needs)}; "
                    f"{entry['task']!r} is a {kind}",
                )
        if "action" in entry and entry["action"] not in action_names:
            raise err(
                f"{key}.action",
                f"unknown action {entry['action']!r}; actions: {', '.join(action_names)}",
            )
        for bound in ("after", "before"):
            if bound in entry:
                _number(err, f"{key}.{bound}", entry[bound])
        extra = set(entry) - {
            *("metric", "below", "above", "name", "task", "action", "after", "before", "why"),
            "baseline",
        }
        if extra:
            raise err(f"{key}.{sorted(extra)[0]}", "unknown criterion field")
        out.append(
            Criterion(
                name=str(entry.get("name", entry["metric"])),
                metric=entry["metric"],
                op=ops[0],
                threshold=_number(err, f"{key}.{ops[0]}", entry[ops[0]]),
                task=entry.get("task"),
                action=entry.get("action"),
                after=entry.get("after"),
                before=entry.get("before"),
                why=str(entry.get("why", "")),
                baseline=_baseline(err, f"{key}.baseline", entry.get("baseline")),
            )
        )
    return out


def _baseline(err, key, name) -> str | None:
    """A comparison criterion's baseline: the name of a shipped scenario."""
    if name is not None and str(name) not in scenario_names():
        raise err(key, f"unknown baseline scenario {name!r}")
    return None if name is None else str(name)


def _coordination(err, spec) -> Coordination | None:
    if spec is None:
        return None
    if not isinstance(spec, dict):
        raise err("coordination", "must be a mapping (amplitude, frequency, direction)")
    d = _vector(err, "coordination.direction", spec.get("direction", [1, 1, 0]), 3)
    if np.linalg.norm(d) == 0:
        raise err("coordination.direction", "must be non-zero")
    return Coordination(
        amplitude=float(spec.get("amplitude", 0.0)),
        frequency=float(spec.get("frequency", 0.2)),
        direction=d / np.linalg.norm(d),
    )
