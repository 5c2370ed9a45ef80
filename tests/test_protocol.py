"""The one solver protocol: the controller follows the solver's declared transitions."""

from __future__ import annotations

import pytest
from hqp.scenarios import spec
from hqp.scenarios.simulator import Simulation

import hqp

#: Two actions, the first ending on a timer at 0.05 s, then a 0.1 s transition.
SCENARIO = """\
name: switch
robot: robust
duration: 0.1
start:
  eta: [8.5, 38.5, -36.0, 0.0, -0.06, 0.5]
transition_time: 0.1
tasks:
  horizontal_attitude: {type: horizontal_attitude}
  vehicle_position: {type: vehicle_position, goal: [10.5, 37.5, -38.0, 0.0, -0.06, 0.5]}
  altitude: {type: altitude}
hierarchy: [horizontal_attitude, vehicle_position, altitude]
actions:
  - {name: go, tasks: [horizontal_attitude, vehicle_position], until: {time: 0.05}}
  - {name: land, tasks: [horizontal_attitude, altitude]}
criteria:
  - {name: level, metric: max_tilt, below: 0.1}
"""


class PhasingCascade(hqp.CascadeQP):
    """The cascade declaring iCAT's way of handling transitions (no iCAT class involved)."""

    transitions = "phase"


class Unclear(hqp.CascadeQP):
    transitions = "mix"


class Undeclared:
    """A solver of its own that says nothing about transitions."""

    backend = "undeclared"

    def __init__(self):
        self.inner = hqp.CascadeQP()

    def solve(self, levels):
        return self.inner.solve(levels)


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    path = tmp_path_factory.mktemp("s") / "switch.yaml"
    path.write_text(SCENARIO)
    return spec.load(path)


def _solves_per_step(sc, solver) -> list[int]:
    traj = Simulation(sc, solver).run(keep_steps=True)
    return [len(step.solutions) for step in traj.steps]


def test_a_blending_solver_solves_both_actions_in_a_transition(scenario):
    counts = _solves_per_step(scenario, hqp.CascadeQP())
    switch = counts.index(2)  # the first step of the transition
    assert switch > 0 and set(counts[:switch]) == {1} and set(counts[switch:]) == {2}


def test_a_phasing_solver_solves_one_hierarchy_whatever_its_class(scenario):
    assert set(_solves_per_step(scenario, PhasingCascade())) == {1}
    assert set(_solves_per_step(scenario, hqp.ICAT())) == {1}


def test_a_solver_that_declares_nothing_is_blended(scenario):
    assert _solves_per_step(scenario, Undeclared()) == _solves_per_step(scenario, hqp.CascadeQP())


def test_a_solver_with_unknown_transitions_is_a_clear_error(scenario):
    with pytest.raises(hqp.ConfigurationError, match="transitions must be"):
        Simulation(scenario, Unclear())
