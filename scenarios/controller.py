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
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np

import hqp
from hqp.protocol import HierarchySolver

from .mission import Mission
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

    @classmethod
    def built(cls, **fields) -> StepResult:
        """The same object as ``StepResult(**fields)`` (every field given), without the frozen
        dataclass's per-field ``object.__setattr__`` (~3 µs per step): its own ``__dict__``
        filled at once."""
        result = object.__new__(cls)
        result.__dict__.update(fields)
        return result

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


class _Plan(NamedTuple):
    """What a ``blend`` step of one (action, previous action) pair evaluates and stacks."""

    evaluators: list[tuple[str, Callable]]  # (task name, its evaluate), in hierarchy order
    levels: list[list[str]]  # the current action's levels (task names)
    old_levels: list[list[str]] | None  # in a transition: the previous action's levels
    # outside a transition the evaluators are the current levels' tasks in order: level k is
    # evaluators[a_k:b_k], (a_k, b_k) = spans[k] (None in a transition)
    spans: list[tuple[int, int]] | None = None


def _plan(mission: Mission, previous: int | None, tasks: dict[str, UVMSTask]) -> _Plan:
    """The tasks of the current action (and of ``previous``'s in a transition), in hierarchy
    order, and both actions' levels (:meth:`Mission.levels`)."""
    action = mission.action
    old = mission.actions[previous] if previous is not None else None
    names = set(action.tasks) | (set(old.tasks) if old is not None else set())
    order = [n for level in mission.hierarchy for n in level if n in names]
    levels = mission.levels(action)
    spans = None
    if old is None and [n for level in levels for n in level] == order:
        ends = np.cumsum([0] + [len(level) for level in levels]).tolist()
        spans = list(zip(ends[:-1], ends[1:], strict=True))
    return _Plan(
        [(n, tasks[n].evaluate) for n in order],
        levels,
        mission.levels(old) if old is not None else None,
        spans,
    )


class _PhasePlan(NamedTuple):
    """What a ``phase`` step of one (action, previous action) pair evaluates and stacks."""

    evaluators: list[tuple[str, Callable, int]]  # (name, evaluate, phase kind: 0 kept, 1 in, 2 out)
    levels: list[list[str]]  # the levels of old ∪ new (Mission.phased_levels' structure)
    current: list[list[str]]  # the current action's levels


def _phase_plan(mission: Mission, previous: int | None, tasks: dict[str, UVMSTask]) -> _PhasePlan:
    """:meth:`Mission.phased_levels`' structure, computed once: which tasks, in which levels,
    each with the kind of its sequencing activation (1, ``s`` or ``1 − s``)."""
    new = set(mission.action.tasks)
    old = set(mission.actions[previous].tasks) if previous is not None else set()
    levels, evaluators = [], []
    for level in mission.hierarchy:
        row = []
        for name in level:
            if name in new:
                kind = 0 if name in old or not old else 1
            elif name in old:
                kind = 2
            else:
                continue
            row.append(name)
            evaluators.append((name, tasks[name].evaluate, kind))
        if row:
            levels.append(row)
    return _PhasePlan(evaluators, levels, mission.levels(mission.action))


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
        # per (action, previous action in a transition): what to evaluate and how to stack it,
        # worked out once (keyed by the actions' indices: ints hash faster than frozen dataclasses)
        self._plans: dict[tuple[int, int | None], _Plan] = {}
        self._phase_plans: dict[tuple[int, int | None], _PhasePlan] = {}

    def step(self, ctx: Context, disturbance: np.ndarray | None = None) -> StepResult:
        start = time.perf_counter()
        s = self._phased(ctx) if self.transitions == "phase" else self._blended(ctx)
        command, solutions = s.command, s.solutions
        if self.coordination:
            command, extra = self._coordinate(ctx, s, disturbance)
            solutions = solutions + extra
        solve_time = 0.0
        for sol in solutions:
            solve_time += sol.solve_time
        return StepResult.built(  # built once, complete (frozen)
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
        mission, t = self.mission, ctx.t
        plan, previous = self._plan_of(self._phase_plans, _phase_plan, t)
        # the sequencing activation a_p of each task (Mission.phased_levels): kept 1, entering
        # s, leaving 1 − s (outside a transition every task is kept)
        s = mission.blend(t) if previous is not None else 1.0
        phases = (1.0, s, 1.0 - s)
        evaluated = {n: ev(ctx, phases[kind]) for n, ev, kind in plan.evaluators}
        solved = [[evaluated[n][0] for n in lvl] for lvl in plan.levels]
        sol = self.solver.solve(solved)
        current = [[evaluated[n][0] for n in lvl] for lvl in plan.current]
        return _Solved(evaluated, sol.x, current, solved, [sol])

    def _plan_of(self, plans: dict, build: Callable, t: float):
        """``(plan, previous action index or None)`` of the step at ``t``: ``plans``' entry for
        (current action, previous action in a transition), built by ``build`` on first use."""
        mission = self.mission
        previous = mission.previous if mission.in_transition(t) else None
        key = (mission.index, previous)
        plan = plans.get(key)
        if plan is None:
            plan = plans[key] = build(mission, previous, self.tasks)
        return plan, previous

    def _blended(self, ctx: Context) -> _Solved:
        """Each action's hierarchy solved, the answers blended in a transition (``blend``)."""
        mission, t = self.mission, ctx.t
        plan, _ = self._plan_of(self._plans, _plan, t)
        evaluated = {n: ev(ctx) for n, ev in plan.evaluators}
        if plan.spans is not None:  # (list slices: one comprehension instead of one per level)
            rows = [task for task, _ in evaluated.values()]
            current = [rows[a:b] for a, b in plan.spans]
        else:
            current = [[evaluated[n][0] for n in lvl] for lvl in plan.levels]
        sol = self.solver.solve(current)
        if plan.old_levels is None:
            return _Solved(evaluated, sol.x, current, current, [sol])
        blend = mission.blend(t)
        old_levels = [[evaluated[n][0] for n in lvl] for lvl in plan.old_levels]
        sol_old = self.solver.solve(old_levels)
        command = (1.0 - blend) * sol_old.x + blend * sol.x
        return _Solved(evaluated, command, current, current, [sol, sol_old], old_levels, blend)

    # -- coordination (Q10) ----------------------------------------------------------------------
    def _coordinate(self, ctx: Context, s: _Solved, disturbance) -> tuple[np.ndarray, list]:
        """The coordinated command and the extra solutions it took."""
        n_arm = self._vehicle_constraint.n_arm
        d = 0.0 if disturbance is None else disturbance
        extra: list[hqp.Solution] = []

        def arm_solve(levels, nu) -> hqp.Solution:  # vehicle velocity fixed to the measured one
            ctx.nu_measured = nu + d
            constraint, _ = self._vehicle_constraint.evaluate(ctx)
            sol = self.solver.solve([[constraint]] + levels)
            extra.append(sol)
            return sol

        nu = s.command[n_arm:]  # (a view: the solution's x is never rewritten; copied below)
        if s.old_levels is None:
            command = arm_solve(s.solved, nu).x.copy()  # [q̇; ν]: this solve's q̇, the first's ν
            command[n_arm:] = nu
            return command, extra
        # "blend" in a transition: coordinate each action with its own ν, then blend
        # (ẏ is linear in the pair, so the blend is the blend of two coordinated commands)
        x_new, x_old, b = s.solutions[0].x, s.solutions[1].x, s.blend
        qdot = (1.0 - b) * arm_solve(s.old_levels, x_old[n_arm:]).x[:n_arm] + b * arm_solve(
            s.solved, x_new[n_arm:]
        ).x[:n_arm]
        return np.concatenate([qdot, nu]), extra
