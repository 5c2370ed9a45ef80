"""Missions: a unified hierarchy, actions drawn from it, triggers and smooth transitions.

An **action** is an ordered subset of the unified hierarchy's tasks; it ends when its trigger
holds and the next action starts (docs/missions.md). Transitions last ``transition_time`` T:

* **iCAT** phases tasks with the sequencing activation ``a_p``: ``Inc(0, T, 0, 1, t − t_s)`` for
  tasks entering, ``Dec(0, T, 0, 1, t − t_s)`` for tasks leaving, 1 for tasks kept; the total
  activation is ``a_internal · a_p`` (the report's Q4.2).
* **The cascaded QP** has no activations: strict priorities make any row either enforced or
  absent, so scaling a row cannot phase it in. During a transition it solves the old and the
  new action's hierarchies and blends ``ẏ = (1 − s) ẏ_old + s ẏ_new``, ``s = Inc(0, T, 0, 1,
  t − t_s)``. Each solution is continuous in the state, so ``ẏ`` is continuous in time; and a
  safety inequality kept in both actions (a convex set of ẏ) holds for the blend too.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hqp.bells import inc


@dataclass(frozen=True)
class Condition:
    """``task``'s logged error ``below``/``above`` a value, or ``time`` spent in the action."""

    task: str | None = None
    below: float | None = None
    above: float | None = None
    time: float | None = None

    def holds(self, errors: dict[str, float], time_in_action: float) -> bool:
        if self.time is not None and time_in_action < self.time:
            return False
        if self.task is None:
            return True
        value = errors[self.task]
        if self.below is not None and not value < self.below:
            return False
        return self.above is None or value > self.above


@dataclass(frozen=True)
class Action:
    """A named, priority-ordered subset of the unified hierarchy and the trigger that ends it."""

    name: str
    tasks: tuple[str, ...]
    until: tuple[Condition, ...] = ()

    def done(self, errors: dict[str, float], time_in_action: float) -> bool:
        return bool(self.until) and all(c.holds(errors, time_in_action) for c in self.until)


@dataclass
class Mission:
    """Sequences actions over a unified hierarchy (levels of task names, highest first)."""

    hierarchy: list[list[str]]
    actions: list[Action]
    transition_time: float = 1.0
    index: int = 0
    t_switch: float = 0.0
    previous: int | None = None
    complete: bool = False
    completed_at: list[float] = field(default_factory=list)

    @property
    def action(self) -> Action:
        return self.actions[self.index]

    def in_transition(self, t: float) -> bool:
        return self.previous is not None and t - self.t_switch < self.transition_time

    def blend(self, t: float) -> float:
        """``s ∈ [0, 1]``: how far the transition into the current action has gone."""
        if self.previous is None:
            return 1.0
        return float(inc(0.0, self.transition_time, 0.0, 1.0, t - self.t_switch))

    def levels(self, action: Action) -> list[list[str]]:
        """``action``'s tasks grouped into the unified hierarchy's levels (empty levels dropped)."""
        chosen = set(action.tasks)
        return [kept for level in self.hierarchy if (kept := [n for n in level if n in chosen])]

    def phased_levels(self, t: float) -> list[list[tuple[str, float]]]:
        """iCAT view: the levels of the old ∪ new action, each task with its ``a_p``."""
        s = self.blend(t)
        new = set(self.action.tasks)
        previous = self.previous if self.in_transition(t) else None
        old = set(self.actions[previous].tasks) if previous is not None else set()
        result = []
        for level in self.hierarchy:
            row = []
            for name in level:
                if name in new:
                    row.append((name, 1.0 if name in old or not old else s))
                elif name in old:
                    row.append((name, 1.0 - s))
            if row:
                result.append(row)
        return result

    def update(self, t: float, errors: dict[str, float]) -> None:
        """After a step ending at ``t``: switch to the next action when the trigger holds."""
        if self.complete or not self.action.done(errors, t - self.t_switch):
            return
        self.completed_at.append(t)
        if self.index + 1 < len(self.actions):
            self.previous, self.index, self.t_switch = self.index, self.index + 1, t
        else:
            self.complete = True
