"""The controller of one step: evaluate the tasks, build the levels, solve (once or twice).

How a transition between two actions is solved is the solver's own declaration
(``solver.transitions``, see :mod:`hqp.protocol`): ``"phase"`` solves one hierarchy of both
actions' tasks with phased activations (iCAT), ``"blend"`` solves each action's hierarchy and
blends the answers (the cascaded QP). The controller never asks which solver it runs.

It also implements the parallel arm–vehicle coordination scheme of docs/missions.md (Q10): solve
the hierarchy for the vehicle velocity ν, then solve again with ``[0, I₆] ẏ = ν_measured`` on top
and keep that solve's joint rates.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np

import hqp
from hqp.protocol import HierarchySolver

from .mission import Action, Mission
from .tasks import Context, UVMSTask, VehicleVelocityConstraint

Levels = list[list[hqp.Task]]


@dataclass(frozen=True)
class StepResult:
    """What one control step produced, for logging and the benchmark.

    ``values`` and ``activations`` (what the log and the mission triggers read) are derived from
    the evaluated tasks on first access, after the step: logging is not part of the step time.
    """

    command: np.ndarray  # ẏ the controller outputs (vehicle part: the reference ν)
    evaluated: dict[str, tuple[hqp.Task, float]]  # task name -> (its rows, its value)
    levels: Levels  # the step's defining hierarchy: the current action's levels
    solved_levels: Levels  # the levels of the first solve ("phase": old ∪ new action)
    solutions: list[hqp.Solution] = field(default_factory=list)
    solve_time: float = 0.0  # s, solver calls only
    task_time: float = 0.0  # s, task evaluation and level assembly
    old_levels: Levels | None = None  # "blend" in a transition: the previous action's levels
    blend: float = 1.0  # ... and the blend s of ẏ = (1 − s) ẏ_old + s ẏ_new

    @cached_property
    def values(self) -> dict[str, float]:
        """Every evaluated task's value (schema: ``value_<task>``)."""
        return {n: v for n, (_, v) in self.evaluated.items()}

    @cached_property
    def activations(self) -> dict[str, float]:
        """Total activation per task, the mean over its rows (one row: the entry itself)."""
        out = {}
        for n, (task, _) in self.evaluated.items():
            a = task.activation
            assert a is not None  # a built Task always holds its activation
            out[n] = float(a[0]) if a.size == 1 else float(a.sum()) / a.size
        return out


class _Solved(NamedTuple):
    """The solves of one step, before coordination."""

    evaluated: dict  # task name -> (hqp task, value)
    command: np.ndarray
    levels: Levels  # the defining hierarchy (current action)
    solved: Levels  # the levels of the first solve
    solutions: list
    old_levels: Levels | None = None
    blend: float = 1.0


class Controller:
    """Runs a :class:`Mission` with a solver of the :class:`hqp.protocol.HierarchySolver` kind."""

    def __init__(
        self,
        mission: Mission,
        tasks: dict[str, UVMSTask],
        solver: HierarchySolver,
        coordination: bool = False,
    ):
        # a solver that does not declare its transitions is blended (any answer can be blended)
        self.transitions = getattr(solver, "transitions", "blend")
        if self.transitions not in ("blend", "phase"):
            raise hqp.ConfigurationError(
                f"solver {solver!r}: transitions must be 'blend' or 'phase', "
                f"got {self.transitions!r}"
            )
        self.mission = mission
        self.tasks = tasks
        self.solver = solver
        self.coordination = coordination
        nv = next(iter(tasks.values())).nv
        self._vehicle_constraint = VehicleVelocityConstraint("vehicle_velocity_constraint", nv)
        # per action (and per transition pair): the task names in hierarchy order, computed
        # once instead of at every step
        self._action_levels: dict[Action, list[list[str]]] = {}
        self._evaluation_order: dict[tuple[Action, Action | None], list[str]] = {}

    def step(self, ctx: Context, disturbance: np.ndarray | None = None) -> StepResult:
        start = time.perf_counter()
        solve = self._phased if self.transitions == "phase" else self._blended
        s = solve(ctx)
        command, solutions = s.command, s.solutions
        if self.coordination:
            command, extra = self._coordinate(ctx, s, disturbance)
            solutions = solutions + extra
        solve_time = sum(sol.solve_time for sol in solutions)
        return StepResult(  # built once, complete (frozen)
            command=command,
            evaluated=s.evaluated,
            levels=s.levels,
            solved_levels=s.solved,
            solutions=solutions,
            solve_time=solve_time,
            task_time=time.perf_counter() - start - solve_time,
            old_levels=s.old_levels,
            blend=s.blend,
        )

    # -- one hierarchy ---------------------------------------------------------------------------
    def _phased(self, ctx: Context) -> _Solved:
        """One solve of both actions' tasks, activations phased by the mission (``phase``)."""
        phased = self.mission.phased_levels(ctx.t)
        evaluated = {n: self.tasks[n].evaluate(ctx, s) for lvl in phased for n, s in lvl}
        solved = [[evaluated[n][0] for n, _ in lvl] for lvl in phased]
        sol = self.solver.solve(solved)
        current = self._levels_of(self.mission.action, evaluated)
        return _Solved(evaluated, sol.x, current, solved, [sol])

    def _blended(self, ctx: Context) -> _Solved:
        """Each action's hierarchy solved, the answers blended in a transition (``blend``)."""
        mission, t = self.mission, ctx.t
        previous = mission.previous if mission.in_transition(t) else None
        old = mission.actions[previous] if previous is not None else None
        tasks = self.tasks
        evaluated = {n: tasks[n].evaluate(ctx) for n in self._order(mission.action, old)}
        current = self._levels_of(mission.action, evaluated)
        sol = self.solver.solve(current)
        if old is None:
            return _Solved(evaluated, sol.x, current, current, [sol])
        blend = mission.blend(t)
        old_levels = self._levels_of(old, evaluated)
        sol_old = self.solver.solve(old_levels)
        command = (1.0 - blend) * sol_old.x + blend * sol.x
        return _Solved(evaluated, command, current, current, [sol, sol_old], old_levels, blend)

    def _order(self, action: Action, old: Action | None) -> list[str]:
        """The tasks of ``action`` (and of ``old`` in a transition), in hierarchy order."""
        key = (action, old)
        order = self._evaluation_order.get(key)
        if order is None:
            names = set(action.tasks) | (set(old.tasks) if old is not None else set())
            order = [n for level in self.mission.hierarchy for n in level if n in names]
            self._evaluation_order[key] = order
        return order

    def _levels_of(self, action: Action, evaluated) -> Levels:
        names = self._action_levels.get(action)
        if names is None:
            names = self._action_levels[action] = self.mission.levels(action)
        return [[evaluated[n][0] for n in lvl] for lvl in names]

    # -- coordination (Q10) ----------------------------------------------------------------------
    def _coordinate(self, ctx: Context, s: _Solved, disturbance) -> tuple[np.ndarray, list]:
        """The coordinated command and the extra solutions it took."""
        n_arm = self._vehicle_constraint.n_arm
        d = 0.0 if disturbance is None else disturbance
        extra: list[hqp.Solution] = []

        def arm_rates(levels, nu):  # second solve: vehicle velocity fixed to the measured one
            ctx.nu_measured = nu + d
            constraint, _ = self._vehicle_constraint.evaluate(ctx)
            sol = self.solver.solve([[constraint]] + levels)
            extra.append(sol)
            return sol.x[:n_arm]

        nu = s.command[n_arm:].copy()
        if s.old_levels is None:
            qdot = arm_rates(s.solved, nu)
        else:
            # "blend" in a transition: coordinate each action with its own ν, then blend
            # (ẏ is linear in the pair, so the blend is the blend of two coordinated commands)
            x_new, x_old, b = s.solutions[0].x, s.solutions[1].x, s.blend
            qdot = (1.0 - b) * arm_rates(s.old_levels, x_old[n_arm:]) + b * arm_rates(
                s.solved, x_new[n_arm:]
            )
        return np.concatenate([qdot, nu]), extra
