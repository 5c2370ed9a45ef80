"""The kinematic simulator (docs/conventions.md): one control step every ``dt``, logging every step.

A step: kinematics → tasks (Jacobians, references, activations) → solve → integrate →
update the mission phase → log. The logged row at ``t`` is the state at ``t`` and the command
computed at ``t``.

A run whose state leaves the doubles (a runaway command integrated until a component is inf, or
kinematics of such a state that are not finite) cannot take another step: the simulator ends it
there, as a failed mission that says why (``Trajectory.stopped``), instead of raising.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import hqp.robots as robots
import numpy as np

from hqp.errors import NonFiniteError

from . import schema
from .controller import Controller
from .mission import Mission
from .solvers import MISSION_DAMPING, make_solver  # noqa: F401 (re-exported)
from .spec import Scenario
from .tasks import Context, make_task


@dataclass
class Trajectory:
    """A run's log: one entry per control step in each column (:mod:`.schema`), plus the
    mission outcome. ``columns["action"]`` holds action indices into ``action_names``."""

    columns: dict[str, np.ndarray]
    action_names: list[str]
    task_params: dict[str, dict]
    completed_at: list[float]
    complete: bool
    steps: list = field(default_factory=list)  # per-step StepResult, when kept
    transition_time: float = 0.0  # s, the mission's action transition time (for criteria)
    task_kinds: dict[str, str] = field(default_factory=dict)  # task name -> task type
    #: Why the simulator ended the run before its horizon and its mission's end ("" when it
    #: did not): the state or the step's kinematics were no longer finite.
    stopped: str = ""

    def column_names(self) -> list[str]:
        return list(self.columns)

    def column_schema(self) -> list[schema.Column]:
        """The columns' names, units and kinds (:func:`schema.trajectory_columns`)."""
        return schema.trajectory_columns(schema.arm_joints(self.columns), self.task_kinds)


class Simulation:
    """A scenario wired to a solver: model, tasks, mission, controller and sensor."""

    def __init__(self, scenario: Scenario, solver):
        self.scenario = scenario
        self.model = robots.load(scenario.robot, arm=scenario.arm or "maris")
        nv = self.model.nv
        self.tasks = {
            name: make_task(kind, name, nv, **params)
            for name, (kind, params) in scenario.tasks.items()
        }
        self.mission = Mission(scenario.hierarchy, scenario.actions, scenario.transition_time)
        self.controller = Controller(
            self.mission, self.tasks, solver, coordination=scenario.coordination is not None
        )
        self.seafloor = robots.Seafloor()
        # docs/robots.md: only the ROBUST vehicle carries the sensor; the model knows which it is.
        has_sensor = self.model.has_altitude_sensor
        self.sensor = robots.AltitudeSensor(self.seafloor) if has_sensor else None

    def run(
        self, duration: float | None = None, keep_steps: bool = False, progress=None
    ) -> Trajectory:
        sc, model = self.scenario, self.model
        duration = sc.duration if duration is None else duration
        n_steps = int(round(duration / sc.dt))
        pose = sc.eta0.copy()  # η = [x y z roll pitch yaw], docs/conventions.md
        q = (model.q0 if sc.q0 is None else sc.q0).copy()
        task_kinds = {name: kind for name, (kind, _) in sc.tasks.items()}
        log = _Log(n_steps, schema.trajectory_columns(model.n_arm, task_kinds))
        steps = []
        stopped = ""
        for i in range(n_steps):
            t = i * sc.dt
            logged = i  # rows kept if the step stops here (its own once it is logged)
            try:
                result, applied = self._step(t, pose, q, log, i)
                logged = i + 1
                if keep_steps:
                    steps.append(result)
                _require_finite("the command ẏ", applied)
                pose, q = model.integrate(pose, q, applied, sc.dt, method=sc.integration)
                _require_finite("the integrated pose η", pose)
                _require_finite("the integrated joints q", q)
            except NonFiniteError as err:
                stopped = f"stopped at t = {t:.3f} s: {err}"
                log.truncate(logged)
                break
            self.mission.update(t + sc.dt, result.values)
            if progress is not None:
                progress(1)
            if self.mission.complete:
                log.truncate(i + 1)
                break
        return Trajectory(
            columns=log.columns,
            action_names=[a.name for a in sc.actions],
            task_params={n: _parameters(task) for n, task in self.tasks.items()},
            completed_at=list(self.mission.completed_at),
            complete=self.mission.complete,
            steps=steps,
            transition_time=self.mission.transition_time,
            task_kinds=task_kinds,
            stopped=stopped,
        )

    def _step(self, t: float, pose, q, log: _Log, i: int):
        """One control step at ``t`` from state ``(pose, q)``, logged as row ``i``: the
        controller's result and the command applied (the disturbance added)."""
        model = self.model
        # The simulated sensor and disturbance are the world, not the controller: they stay
        # outside the timing (step = kinematics + controller step).
        altitude = self._altitude(pose)
        start = time.perf_counter()
        kin = model.trusted_kinematics(pose, q)  # the loop's own fresh arrays
        ctx = Context(t=t, kin=kin, model=model, altitude=altitude)
        kin_time = time.perf_counter() - start
        disturbance = self._disturbance(t, kin)
        start = time.perf_counter()
        result = self.controller.step(ctx, disturbance)
        step_time = kin_time + (time.perf_counter() - start)
        applied = result.command.copy()
        if disturbance is not None:
            applied[model.n_arm :] += disturbance
        row = self._row(t, pose, q, kin, ctx, result, disturbance)
        row.update(kinematics_time=kin_time, step_time=step_time)
        log.record(i, row)
        return result, applied

    def _row(self, t, pose, q, kin, ctx, result, disturbance) -> dict[str, float]:
        """The logged values of one step, by schema column (timings of the step aside)."""
        n_arm, model = self.model.n_arm, self.model
        row: dict[str, float] = {schema.TIME: t, schema.ACTION: self.mission.index}
        row.update(zip(schema.POSE, pose, strict=True))
        row.update(zip(schema.joints(n_arm), q, strict=True))
        row.update(zip(schema.command(n_arm), result.command, strict=True))
        world = kin.wRv @ disturbance[:3] if disturbance is not None else np.zeros(3)
        row.update(zip(schema.DISTURBANCE, world, strict=True))
        row.update(zip(schema.TOOL, kin.wTt[:3, 3], strict=True))
        row.update(
            altitude=ctx.altitude,
            clearance=self.seafloor.clearance(kin.wTv[:3, 3]),
            tilt=float(np.arccos(np.clip(kin.wRv[2, 2], -1.0, 1.0))),
            manipulability=kin.manipulability,
            joint_margin=float(np.min(np.minimum(q - model.jlmin, model.jlmax - q))),
            task_time=result.task_time,
            solve_time=result.solve_time,
            qp_calls=sum(getattr(s, "qp_calls", 0) for s in result.solutions),
            fallbacks=sum(len(getattr(s, "fallbacks", None) or ()) for s in result.solutions),
        )
        row.update((schema.activation(n), v) for n, v in result.activations.items())
        row.update((schema.task_value(n), v) for n, v in result.values.items())
        return row

    def _altitude(self, pose: np.ndarray) -> float:
        """The sensor's projected altitude a (inf without a sensor or without a hit)."""
        if self.sensor is None:
            return np.inf
        return self.sensor.measure(robots.pose_from_eta(pose))[1]

    def _disturbance(self, t: float, kin) -> np.ndarray | None:
        """The Q10 disturbance: a world-frame linear velocity rotated into <v>. (``wRv`` is
        rebuilt from the pose, the same matrix as ``kin.wRv``: reading that would compute the
        controller's cached attitude outside the step's timing.)"""
        coord = self.scenario.coordination
        if coord is None:
            return None
        eta = kin.eta
        wRv = robots.rot(eta[3], eta[4], eta[5])
        return np.concatenate([wRv.T @ coord.velocity(t), np.zeros(3)])


def _require_finite(what: str, values: np.ndarray) -> None:
    """NonFiniteError naming ``what`` and its components that are not finite (the integrator
    and the next step's kinematics trust the state)."""
    if math.isfinite(values.sum()):  # NaN and inf propagate through a sum: all finite
        return
    bad = np.flatnonzero(~np.isfinite(values))  # a finite sum's overflow is no failure
    if bad.size:
        raise NonFiniteError(f"{what} is not finite at components {bad.tolist()}")


def _parameters(task) -> dict:
    """A task's public attributes (its parameters), not the arrays it precomputes from them."""
    return {k: v for k, v in vars(task).items() if not k.startswith("_")}


class _Log:
    """Preallocated columns of the schema, filled one step at a time."""

    def __init__(self, n: int, columns: list[schema.Column]):
        self.columns = {col.name: np.full(n, np.nan) for col in columns}

    def record(self, i: int, row: dict[str, float]) -> None:
        for key, value in row.items():
            self.columns[key][i] = value

    def truncate(self, n: int) -> None:
        self.columns = {k: v[:n] for k, v in self.columns.items()}
