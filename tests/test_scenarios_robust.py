"""The ROBUST exercise scenarios (Q1–Q7 and the template): each file is complete and runs.

Each scenario is loaded and simulated for 0.5 s with both solvers; its criteria are evaluated
(not asserted: 0.5 s is far too short for the exercise's outcome — the full runs are the
benchmark's job). Also checks the start states and goals of docs/exercises.md, and that the
variants of
an exercise differ only where they should, so a comparison between them means what its
``why`` says.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hqp.scenarios import spec
from hqp.scenarios.simulator import Simulation, make_solver

ROBUST = [
    "robust-template",
    "q1",
    "q1-2-no-ha",
    "q1-2-with-ha",
    "q1-3-position-above-ha",
    "q2-hmin-1",
    "q2-hmin-5",
    "q2-hmin-10",
    "q3",
    "q4",
    "q5",
    "q5-gain-medium",
    "q5-gain-small",
    "q5-bias",
    "q5-4-no-distance",
    "q5-4-distance",
    "q6",
    "q7",
]
ROCK = [12.2025, 37.3748, -39.886]
PI = math.pi
#: docs/exercises.md start states.
START = {
    "q1": [10.5, 35.5, -36.0, 0.0, 0.0, PI / 2],
    "q2": [48.5, 11.5, -33.0, 0.0, 0.0, -PI / 2],
    "q3": [10.5, 37.5, -38.0, 0.0, -0.06, 0.5],
    "q4": [8.5, 38.5, -36.0, 0.0, -0.06, 0.5],
}
WAYPOINT = [10.5, 37.5, -38.0, 0.0, -0.06, 0.5]


def _start_of(name: str) -> list[float]:
    if name.startswith("q1"):
        return START["q1"]
    if name.startswith("q2"):
        return START["q2"]
    if name == "q3":
        return START["q3"]
    return START["q4"]  # q4–q7 and the template


def _solver(name):
    return make_solver(name)  # the solvers as missions build them (the damped cascade)


@pytest.mark.parametrize("name", ROBUST)
def test_file_is_complete(name):
    sc = spec.load(name)
    assert sc.robot == "robust"
    assert sc.title and sc.description.strip()
    assert sc.quick_duration <= 5.0 < sc.duration <= 90.0 or name in ("q4", "robust-template")
    np.testing.assert_allclose(sc.eta0, _start_of(name), atol=1e-12)
    for c in sc.criteria:
        assert c.why.strip(), f"{name}: criterion {c.name!r} has no why"
    order = [n for level in sc.hierarchy for n in level]
    for action in sc.actions:  # every action's tasks appear in the unified hierarchy's order
        assert list(action.tasks) == sorted(action.tasks, key=order.index)
    for kind, params in sc.tasks.values():  # every target is the rock, every tool goal too
        if kind in ("alignment_to_target", "distance_to_target"):
            np.testing.assert_allclose(params["target"], ROCK)
        if kind == "tool_position":
            np.testing.assert_allclose(params["goal_position"], ROCK)
            np.testing.assert_allclose(params["goal_rpy"], [0.0, PI, PI / 2], atol=1e-12)
        if kind == "vehicle_position" and name[:2] in ("q4", "q5", "q6", "q7"):
            np.testing.assert_allclose(params["goal"], WAYPOINT)


@pytest.mark.parametrize("solver", ["icat", "cascade"])
@pytest.mark.parametrize("name", ROBUST)
def test_runs_briefly(name, solver):
    sc = spec.load(name)
    traj = Simulation(sc, _solver(solver)).run(0.5)
    assert traj.columns["t"].size == 100
    for key in ("x", "y", "z", "q1", "qdot1", "vx", "altitude", "clearance", "tilt"):
        assert np.all(np.isfinite(traj.columns[key])), key
    for c in sc.criteria:
        result = c.evaluate(traj)
        assert isinstance(result["passed"], bool)


def _tasks_without(sc, *names):
    return {k: v for k, v in sc.tasks.items() if k not in names}


def _param(sc, task, key):
    return sc.tasks[task][1][key]


def test_q1_variants_differ_only_where_they_should():
    no_ha, with_ha, swapped = (
        spec.load(n) for n in ("q1-2-no-ha", "q1-2-with-ha", "q1-3-position-above-ha")
    )
    goal = [10.5, 37.5, -38.0, 0.0, -PI / 2, 0.0]
    for sc in (no_ha, with_ha, swapped):
        np.testing.assert_allclose(_param(sc, "vehicle_position", "goal"), goal, atol=1e-12)
    assert _tasks_without(with_ha, "horizontal_attitude") == no_ha.tasks
    assert with_ha.tasks == swapped.tasks
    assert with_ha.hierarchy == [["horizontal_attitude"], ["vehicle_position"]]
    assert swapped.hierarchy == with_ha.hierarchy[::-1]
    q1 = spec.load("q1")
    np.testing.assert_allclose(
        _param(q1, "vehicle_position", "goal"), [10.5, 37.5, -38.0, 0, 0, 0], atol=1e-12
    )


def test_q2_variants_differ_only_in_h_min():
    scs = [spec.load(f"q2-hmin-{h}") for h in (1, 5, 10)]
    for sc, h in zip(scs, (1, 5, 10), strict=True):
        assert _param(sc, "minimum_altitude", "h_min") == h
        assert sc.hierarchy == [["minimum_altitude"], ["horizontal_attitude"], ["vehicle_position"]]
        others = {k: v for k, v in sc.tasks["minimum_altitude"][1].items() if k != "h_min"}
        assert others == {
            k: v for k, v in scs[0].tasks["minimum_altitude"][1].items() if k != "h_min"
        }
        assert _tasks_without(sc, "minimum_altitude") == _tasks_without(scs[0], "minimum_altitude")
        np.testing.assert_allclose(
            _param(sc, "vehicle_position", "goal"), [50.0, -12.5, -33.0, 0, 0, -PI / 2]
        )


def test_q5_sweep_differs_only_in_the_alignment_reference():
    base = spec.load("q5")
    sweep = {n: spec.load(n) for n in ("q5-gain-medium", "q5-gain-small", "q5-bias")}
    gains = {n: _param(sc, "alignment", "gain") for n, sc in sweep.items()}
    assert _param(base, "alignment", "gain") > gains["q5-gain-medium"] > gains["q5-gain-small"]
    assert gains["q5-bias"] == gains["q5-gain-small"]  # the bias fixes the very small gain
    assert _param(sweep["q5-bias"], "alignment", "bias") > 0
    for sc in sweep.values():
        assert _tasks_without(sc, "alignment") == _tasks_without(base, "alignment")
        assert sc.hierarchy == base.hierarchy and sc.actions == base.actions


def test_q5_4_q6_q7_differ_only_where_they_should():
    without, with_d, q6, q7 = (
        spec.load(n) for n in ("q5-4-no-distance", "q5-4-distance", "q6", "q7")
    )
    assert _tasks_without(with_d, "distance") == without.tasks
    assert [a.tasks for a in without.actions] == [
        tuple(n for n in a.tasks if n != "distance") for a in with_d.actions
    ]
    assert q6.tasks == with_d.tasks and q6.actions == with_d.actions
    assert _tasks_without(q7, "joint_limits") == q6.tasks
    assert q7.actions[2].tasks == ("vehicle_null_velocity", "joint_limits", "tool")
    assert q7.hierarchy[0] == ["vehicle_null_velocity"]
