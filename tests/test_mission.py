"""Missions: triggers switch actions, and the switch is smooth for both solvers."""

import numpy as np
import pytest
import yaml
from hqp.scenarios import spec
from hqp.scenarios.mission import Action, Condition, Mission
from hqp.scenarios.simulator import Simulation

import hqp

WAYPOINT = [10.5, 37.5, -38.0, 0.0, 0.0, 0.5]
#: Largest per-step change of any ẏ component (m/s or rad/s per 5 ms step) accepted across an
#: action switch phased over T = 1 s. Leaving and entering references are saturated at 0.5 each,
#: so the blend moves a component by at most (0.5 + 0.5)·(π/2)·dt/T ≈ 0.008 per step at the
#: steepest point of the bell; iCAT's response to a partly active row is not linear in its
#: activation (up to ~2× steeper mid-way), hence 0.02. The unphased switch jumps by ~0.43.
SWITCH_JUMP_BOUND = 0.02


def _mission(transition=1.0):
    return Mission(
        hierarchy=[["a"], ["b"], ["c"]],
        actions=[
            Action("one", ("a", "b"), (Condition(task="b", below=0.1),)),
            Action("two", ("a", "c")),
        ],
        transition_time=transition,
    )


def test_action_switches_when_its_trigger_holds():
    m = _mission()
    m.update(1.0, {"b": 0.5})
    assert m.action.name == "one"
    m.update(2.0, {"b": 0.05})
    assert m.action.name == "two" and m.completed_at == [2.0] and not m.complete


def test_icat_phasing_scales_entering_and_leaving_tasks():
    m = _mission(transition=1.0)
    m.update(2.0, {"b": 0.0})
    halfway = dict(x for level in m.phased_levels(2.5) for x in level)
    assert halfway["a"] == 1.0  # kept
    assert halfway["b"] == pytest.approx(0.5) and halfway["c"] == pytest.approx(0.5)
    after = dict(x for level in m.phased_levels(3.5) for x in level)
    assert after == {"a": 1.0, "c": 1.0}


def _landing_scenario(tmp_path, transition_time):
    data = {
        "name": "switch",
        "robot": "robust",
        "duration": 4.0,
        "start": {"eta": [10.2, 37.3, -37.8, 0.0, 0.0, 0.5]},
        "transition_time": transition_time,
        "tasks": {
            "ha": {"type": "horizontal_attitude"},
            "vp": {"type": "vehicle_position", "goal": WAYPOINT},
            "alt": {"type": "altitude"},
        },
        "hierarchy": ["ha", "vp", "alt"],
        "actions": [
            {"name": "go", "tasks": ["ha", "vp"], "until": {"task": "vp", "below": 0.3}},
            {"name": "land", "tasks": ["ha", "alt"]},
        ],
        "criteria": [{"metric": "actions_completed", "above": 0.5}],
    }
    path = tmp_path / f"switch-{transition_time}.yaml"
    path.write_text(yaml.safe_dump(data))
    return spec.load(path)


def _switch_jump(scenario, solver):
    traj = Simulation(scenario, solver).run()
    c = traj.columns
    assert len(traj.completed_at) == 1, "the trigger should have fired"
    names = [k for k in c if k.startswith("qdot")] + ["vx", "vy", "vz", "wx", "wy", "wz"]
    ydot = np.column_stack([c[k] for k in names])
    jumps = np.max(np.abs(np.diff(ydot, axis=0)), axis=1)
    switch = int(np.searchsorted(c["t"], traj.completed_at[0]))
    return jumps[max(switch - 5, 0) :].max()


@pytest.mark.parametrize("solver", [hqp.ICAT(), hqp.CascadeQP("quadprog")], ids=repr)
def test_action_switch_is_smooth(tmp_path, solver):
    smooth = _switch_jump(_landing_scenario(tmp_path, 1.0), solver)
    abrupt = _switch_jump(_landing_scenario(tmp_path, 0.005), solver)
    assert smooth < SWITCH_JUMP_BOUND
    assert abrupt > 5 * SWITCH_JUMP_BOUND  # the bound discriminates: without phasing, a jump


def test_a_run_records_the_task_parameters_not_their_precomputed_arrays():
    sim = Simulation(spec.load("q1"), hqp.CascadeQP("quadprog"))
    traj = sim.run(duration=0.05)
    for name, params in traj.task_params.items():
        assert params["name"] == name
        assert not [k for k in params if k.startswith("_")], name
    goal = traj.task_params["vehicle_position"]["goal"]
    assert np.array_equal(np.asarray(goal, float), sim.tasks["vehicle_position"].goal)
