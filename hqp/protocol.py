"""The one solver protocol the controller, the simulator and the benchmark rely on.

A hierarchical solver answers ``solve(levels) -> Solution`` (docs/cascade.md, docs/icat.md) and
says, through ``transitions``, how a mission switches from one action to the next with it:

* ``"blend"`` (the cascaded QP): solve the outgoing and the incoming action's hierarchies and
  blend the two answers, ``ẏ = (1 − s) ẏ_old + s ẏ_new`` with the mission's blend ``s``;
* ``"phase"`` (iCAT): solve one hierarchy holding the tasks of both actions, their
  activations phased out and in by the mission's sequencing activation.

A solver that does not declare ``transitions`` is blended.

The solution reports, when the solver measures them, ``level_times`` (s, one per level, then
the minimum-norm level), ``active_sets`` and ``fallbacks`` (level → how it was answered); code
reading them uses ``getattr(solution, name, None)`` so that a solver without them still fits.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal, Protocol

from .solution import Solution
from .tasks import Task

Transitions = Literal["blend", "phase"]


class HierarchySolver(Protocol):
    """What a solver must offer to run missions and benchmarks."""

    @property
    def backend(self) -> str:
        """The QP backend's name, or the solver's own (``"icat"``)."""
        ...

    @property
    def transitions(self) -> str:
        """How a transition between two actions is solved: a :data:`Transitions` value."""
        ...

    def solve(self, levels: Sequence[Sequence[Task]]) -> Solution: ...
