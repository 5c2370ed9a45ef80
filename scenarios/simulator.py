"""The kinematic simulator (docs/conventions.md): one control step every ``dt``, logging every step.

A step: kinematics → tasks (Jacobians, references, activations) → solve → integrate →
update the mission phase → log. The logged row at ``t`` is the state at ``t`` and the command
computed at ``t``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import hqp.robots as robots
import numpy as np

import hqp
from hqp.icat_fast import FastICAT

from .controller import Controller
from .mission import Mission
from .spec import Scenario
from .tasks import Context, make_task

STATE_COLUMNS = ["t", "x", "y", "z", "roll", "pitch", "yaw"]
VEHICLE_COLUMNS = ["vx", "vy", "vz", "wx", "wy", "wz"]


@dataclass
class Trajectory:
    """A run's log: one entry per control step in each column, plus the mission outcome."""

    columns: dict[str, np.ndarray]
    action_names: list[str]
    task_params: dict[str, dict]
    completed_at: list[float]
    complete: bool
    steps: list = field(default_factory=list)  # per-step StepResult, when kept
    transition_time: float = 0.0  # s, the mission's action transition time (for criteria)

    def column_names(self) -> list[str]:
        return list(self.columns)


#: Damping μ of the cascaded QP in missions (see :class:`hqp.CascadeQP`): equality levels
#: minimise ``‖w‖² + μ‖Δẏ‖²``, capping the gain from a task rate to ẏ at 1/(2√μ) ≈ 16 near a
#: singularity, as iCAT's regularisation does. Without it the cascade follows an unreachable
#: tool goal into the arm's singularity (q5-4-no-distance: joint rates ~10³ rad/s) and
#: chatters when a joint limit leaves the tool task a singular arm (q7).
MISSION_DAMPING = 1e-3


def make_solver(name: str):
    """``icat``, ``cascade[:BACKEND]`` (damped, default backend quadprog), or
    ``cascade-exact[:BACKEND]`` (no damping: the exact lexicographic answer at every step)."""
    if name in ("icat", "icat-ref"):  # the fast paths by default; "-ref": the references
        return hqp.ICAT() if name == "icat-ref" else FastICAT()
    kind, _, backend = name.partition(":")
    kind, ref = kind.removesuffix("-ref"), kind.endswith("-ref")
    if kind in ("cascade", "cascade-exact"):
        damping = MISSION_DAMPING if kind == "cascade" else 0.0
        kernel = "numpy" if ref else "numba"
        return hqp.CascadeQP(backend=backend or "quadprog", damping=damping, kernel=kernel)
    raise hqp.ConfigurationError(
        f"unknown solver {name!r}; use icat, cascade[:BACKEND] or cascade-exact[:BACKEND]"
    )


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
        eta = sc.eta0.copy()
        q = (model.q0 if sc.q0 is None else sc.q0).copy()
        log = _Log(n_steps, model.n_arm, list(self.tasks))
        steps = []
        for i in range(n_steps):
            t = i * sc.dt
            # The simulated sensor is the world, not the controller: it stays outside the timing.
            altitude = self._altitude(eta)
            start = time.perf_counter()
            kin = model.kinematics(eta, q)
            ctx = Context(t=t, kin=kin, model=model, altitude=altitude)
            kin_time = time.perf_counter() - start
            disturbance = self._disturbance(t, kin)
            result = self.controller.step(ctx, disturbance)
            step_time = time.perf_counter() - start
            applied = result.command.copy()
            if disturbance is not None:
                applied[model.n_arm :] += disturbance
            log.record(i, t, eta, q, kin, ctx, result, self, kin_time, step_time, disturbance)
            if keep_steps:
                steps.append(result)
            eta, q = model.integrate(eta, q, applied, sc.dt, method=sc.integration)
            self.mission.update(t + sc.dt, result.errors)
            if progress is not None:
                progress(1)
            if self.mission.complete:
                log.truncate(i + 1)
                break
        return Trajectory(
            columns=log.columns,
            action_names=[a.name for a in sc.actions],
            task_params={n: vars(task) for n, task in self.tasks.items()},
            completed_at=list(self.mission.completed_at),
            complete=self.mission.complete,
            steps=steps,
            transition_time=self.mission.transition_time,
        )

    def _altitude(self, eta: np.ndarray) -> float:
        """The sensor's projected altitude a (inf without a sensor or without a hit)."""
        if self.sensor is None:
            return np.inf
        return self.sensor.measure(robots.pose_from_eta(eta))[1]

    def _disturbance(self, t: float, kin) -> np.ndarray | None:
        """The Q10 disturbance: a world-frame linear velocity rotated into <v>."""
        coord = self.scenario.coordination
        if coord is None:
            return None
        return np.concatenate([kin.wRv.T @ coord.velocity(t), np.zeros(3)])


class _Log:
    """Preallocated columns, filled one step at a time."""

    def __init__(self, n: int, n_arm: int, task_names: list[str]):
        names = (
            STATE_COLUMNS
            + [f"q{i + 1}" for i in range(n_arm)]
            + [f"qdot{i + 1}" for i in range(n_arm)]
            + VEHICLE_COLUMNS
            + ["dvx", "dvy", "dvz", "altitude", "clearance", "tilt", "action"]
            + ["tool_x", "tool_y", "tool_z", "manipulability", "joint_margin"]
            + [f"a_{n}" for n in task_names]
            + [f"e_{n}" for n in task_names]
            + ["kinematics_time", "task_time", "solve_time", "step_time", "qp_calls"]
        )
        self.columns = {name: np.full(n, np.nan) for name in names}
        self.n_arm = n_arm
        self.task_names = task_names

    def record(self, i, t, eta, q, kin, ctx, result, sim, kin_time, step_time, disturbance):
        c, n_arm = self.columns, self.n_arm
        row = {"t": t, "action": sim.mission.index}
        row.update(zip(STATE_COLUMNS[1:], eta, strict=True))
        row.update((f"q{k + 1}", v) for k, v in enumerate(q))
        row.update((f"qdot{k + 1}", v) for k, v in enumerate(result.command[:n_arm]))
        row.update(zip(VEHICLE_COLUMNS, result.command[n_arm:], strict=True))
        if disturbance is not None:
            world = kin.wRv @ disturbance[:3]
            row.update(dvx=world[0], dvy=world[1], dvz=world[2])
        else:
            row.update(dvx=0.0, dvy=0.0, dvz=0.0)
        p = kin.wTv[:3, 3]
        tilt = float(np.arccos(np.clip(kin.wRv[2, 2], -1.0, 1.0)))
        tool = kin.wTt[:3, 3]
        row.update(
            altitude=ctx.altitude,
            clearance=sim.seafloor.clearance(p),
            tilt=tilt,
            tool_x=tool[0],
            tool_y=tool[1],
            tool_z=tool[2],
            manipulability=kin.manipulability,
            joint_margin=float(np.min(np.minimum(q - sim.model.jlmin, sim.model.jlmax - q))),
            kinematics_time=kin_time,
            task_time=result.task_time,
            solve_time=result.solve_time,
            step_time=step_time,
            qp_calls=sum(getattr(s, "qp_calls", 0) for s in result.solutions),
        )
        row.update((f"a_{n}", v) for n, v in result.activations.items())
        row.update((f"e_{n}", v) for n, v in result.errors.items())
        for key, value in row.items():
            c[key][i] = value

    def truncate(self, n: int) -> None:
        self.columns = {k: v[:n] for k, v in self.columns.items()}
