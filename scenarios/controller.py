"""The controller of one step: evaluate the tasks, build the levels, solve (once or twice).

It also implements the parallel arm–vehicle coordination scheme of docs/missions.md (Q10): solve the
hierarchy for the vehicle velocity ν, then solve again with ``[0, I₆] ẏ = ν_measured`` on top
and keep that solve's joint rates.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

import hqp

from .mission import Mission
from .tasks import Context, UVMSTask, VehicleVelocityConstraint


@dataclass
class StepResult:
    """What one control step produced, for logging and the benchmark."""

    command: np.ndarray  # ẏ the controller outputs (vehicle part: the reference ν)
    errors: dict[str, float]  # every evaluated task's error
    activations: dict[str, float]  # total activation per task (mean over rows)
    levels: list  # the hqp levels of the step's defining hierarchy (current action)
    solved_levels: list  # the levels handed to the solver (iCAT: old ∪ new action, phased)
    solutions: list = field(default_factory=list)
    solve_time: float = 0.0  # s, solver calls only
    task_time: float = 0.0  # s, task evaluation and level assembly
    old_levels: list | None = None  # cascaded QP in a transition: the previous action's levels
    blend: float = 1.0  # ... and the blend s of ẏ = (1 − s) ẏ_old + s ẏ_new


class Controller:
    """Runs a :class:`Mission` with a solver (``hqp.ICAT()`` or ``hqp.CascadeQP(...)``)."""

    def __init__(self, mission: Mission, tasks: dict[str, UVMSTask], solver, coordination=False):
        self.mission = mission
        self.tasks = tasks
        self.solver = solver
        self.is_icat = isinstance(solver, hqp.ICAT)
        self.coordination = coordination
        nv = next(iter(tasks.values())).nv
        self._vehicle_constraint = VehicleVelocityConstraint("vehicle_velocity_constraint", nv)

    def step(self, ctx: Context, disturbance: np.ndarray | None = None) -> StepResult:
        start = time.perf_counter()
        result = self._solve_hierarchy(ctx)
        if self.coordination:
            self._coordinate(ctx, result, disturbance)
        result.task_time = time.perf_counter() - start - result.solve_time
        return result

    # -- one hierarchy ---------------------------------------------------------------------------
    def _solve_hierarchy(self, ctx: Context) -> StepResult:
        mission, t = self.mission, ctx.t
        old_levels, blend = None, 1.0
        if self.is_icat:
            phased = mission.phased_levels(t)
            evaluated = {n: self.tasks[n].evaluate(ctx, s) for lvl in phased for n, s in lvl}
            levels = [[evaluated[n][0] for n, _ in lvl] for lvl in phased]
            current = self._levels_of(mission.action, evaluated)
            sol = self._solve(levels)
            command, solutions = sol.x, [sol]
        else:
            names = set(mission.action.tasks)
            old = mission.actions[mission.previous] if mission.in_transition(t) else None
            if old is not None:
                names |= set(old.tasks)
            evaluated = {n: self.tasks[n].evaluate(ctx) for n in self._ordered(names)}
            current = levels = self._levels_of(mission.action, evaluated)
            sol = self._solve(current)
            command, solutions = sol.x, [sol]
            if old is not None:
                blend = mission.blend(t)
                old_levels = self._levels_of(old, evaluated)
                sol_old = self._solve(old_levels)
                command = (1.0 - blend) * sol_old.x + blend * sol.x
                solutions.append(sol_old)
        errors = {n: e for n, (_, e) in evaluated.items()}
        activations = {n: float(np.mean(task.activation)) for n, (task, _) in evaluated.items()}
        result = StepResult(command, errors, activations, current, levels, solutions)
        result.solve_time = sum(sol.solve_time for sol in solutions)
        result.old_levels, result.blend = old_levels, blend
        return result

    def _ordered(self, names: set[str]) -> list[str]:
        return [n for level in self.mission.hierarchy for n in level if n in names]

    def _levels_of(self, action, evaluated) -> list[list[hqp.Task]]:
        return [[evaluated[n][0] for n in lvl] for lvl in self.mission.levels(action)]

    def _solve(self, levels):
        return self.solver.solve(levels)

    # -- coordination (Q10) ----------------------------------------------------------------------
    def _coordinate(self, ctx: Context, result: StepResult, disturbance) -> None:
        n_arm = self._vehicle_constraint.n_arm
        d = 0.0 if disturbance is None else disturbance

        def arm_rates(levels, nu):  # second solve: vehicle velocity fixed to the measured one
            ctx.nu_measured = nu + d
            constraint, _ = self._vehicle_constraint.evaluate(ctx)
            sol = self._solve([[constraint]] + levels)
            result.solutions.append(sol)
            result.solve_time += sol.solve_time
            return sol.x[:n_arm]

        nu = result.command[n_arm:].copy()
        if result.old_levels is None:
            qdot = arm_rates(result.solved_levels, nu)
        else:
            # cascaded QP in a transition: coordinate each action with its own ν, then blend
            # (ẏ is linear in the pair, so the blend is the blend of two coordinated commands)
            x_new, x_old, s = result.solutions[0].x, result.solutions[1].x, result.blend
            qdot = (1.0 - s) * arm_rates(result.old_levels, x_old[n_arm:]) + s * arm_rates(
                result.solved_levels, x_new[n_arm:]
            )
        result.command = np.concatenate([qdot, nu])
