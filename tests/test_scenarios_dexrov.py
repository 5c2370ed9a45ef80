"""The DexROV exercise scenarios (Q8–Q10 and the template): each file is complete and runs.

Each scenario is loaded and simulated for 0.5 s with both solvers; its criteria are evaluated
(not asserted: 0.5 s is far too short for the exercise's outcome — the full runs are the
benchmark's job). Also checks that the two variants of an exercise differ only where they
should, so a comparison between them means what its ``why`` says.
"""

from __future__ import annotations

import numpy as np
import pytest
from hqp.scenarios import spec
from hqp.scenarios.simulator import Simulation, make_solver

DEXROV = ["dexrov-template", "q8", "q8-single-phase", "q9", "q10-small", "q10-large"]
START = [-1.9379, 4.3813, -29.8242, 0.0, 0.0, 0.0]
TOOL_GOAL = [-1.94, 10.66, -31.47 + 0.6]


def _solver(name):
    return make_solver(name)  # the solvers as missions build them (the damped cascade)


@pytest.mark.parametrize("name", DEXROV)
def test_file_is_complete(name):
    sc = spec.load(name)
    assert sc.robot == "dexrov"
    assert sc.title and sc.description.strip()
    assert sc.quick_duration <= 5.0 < sc.duration <= 60.0
    np.testing.assert_allclose(sc.eta0, START)
    kind, params = sc.tasks["tool_position"] if "tool_position" in sc.tasks else (None, None)
    assert kind == "tool_position"
    np.testing.assert_allclose(params["goal_position"], TOOL_GOAL, atol=1e-12)
    np.testing.assert_allclose(params["goal_rpy"], [np.pi, 0.0, 0.0], atol=1e-12)
    for c in sc.criteria:
        assert c.why.strip(), f"{name}: criterion {c.name!r} has no why"
    # every action's tasks appear in the unified hierarchy's order
    order = [n for level in sc.hierarchy for n in level]
    for action in sc.actions:
        assert list(action.tasks) == sorted(action.tasks, key=order.index)


@pytest.mark.filterwarnings("ignore:All-NaN slice")  # "after: 35 s" selects nothing in 0.5 s
@pytest.mark.parametrize("solver", ["icat", "cascade"])
@pytest.mark.parametrize("name", DEXROV)
def test_runs_briefly(name, solver):
    sc = spec.load(name)
    traj = Simulation(sc, _solver(solver)).run(0.5)
    assert traj.columns["t"].size == 100
    for key in ("x", "y", "z", "q1", "qdot1", "vx", "manipulability", "tilt"):
        assert np.all(np.isfinite(traj.columns[key])), key
    for c in sc.criteria:
        result = c.evaluate(traj)
        assert isinstance(result["passed"], bool)


def _tasks_without(sc, *names):
    return {k: v for k, v in sc.tasks.items() if k not in names}


def test_variants_differ_only_where_they_should():
    q8, single, q9 = spec.load("q8"), spec.load("q8-single-phase"), spec.load("q9")
    small, large = spec.load("q10-small"), spec.load("q10-large")
    # single phase = q8's manipulation action alone
    assert [a.tasks for a in single.actions] == [q8.actions[1].tasks]
    assert _tasks_without(q8, "vehicle_position") == single.tasks
    # q9 = q8 + the preferred shape at the bottom of the manipulation action
    assert _tasks_without(q9, "preferred_shape") == q8.tasks
    assert q9.hierarchy[-1] == ["preferred_shape"]
    assert q9.actions[1].tasks == (*q8.actions[1].tasks, "preferred_shape")
    # Q10 = Q9 + coordination; the two amplitudes are the only difference
    for sc in (small, large):
        assert sc.tasks == q9.tasks and sc.hierarchy == q9.hierarchy
        assert [a.tasks for a in sc.actions] == [a.tasks for a in q9.actions]
    assert (small.coordination.amplitude, large.coordination.amplitude) == (0.2, 1.0)
    assert small.coordination.frequency == large.coordination.frequency == 0.2
    np.testing.assert_allclose(small.coordination.direction, np.array([1, 1, 0]) / np.sqrt(2))
    np.testing.assert_allclose(large.coordination.direction, small.coordination.direction)
