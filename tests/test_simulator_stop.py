"""A run whose state leaves the doubles ends as a failed mission that says why, never raises.

The runaway mission q10-large on ``cascade-exact`` (docs/fidelity.md) drove ‖ẏ‖ past 1e280; the
state then overflowed and the controller's tasks were handed non-finite kinematics
(``NonFiniteError`` out of ``Simulation.run``). Here a solver that answers a runaway command
reproduces both ways a state stops being finite in seconds of simulated time.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hqp.scenarios import judge, spec
from hqp.scenarios.report import read_trajectory, summarize, write_trajectory
from hqp.scenarios.simulator import Simulation

import hqp

#: Steps answered normally before the runaway starts.
NORMAL_STEPS = 5


class _Runaway:
    """iCAT's answer for :data:`NORMAL_STEPS` steps, then every component set to ``value``."""

    def __init__(self, value: float):
        self._inner = hqp.ICAT()
        self.value = value
        self.calls = 0

    backend = "icat"
    transitions = "phase"

    def solve(self, levels):
        sol = self._inner.solve(levels)
        self.calls += 1
        if self.calls <= NORMAL_STEPS:
            return sol
        return dataclasses.replace(sol, x=np.full_like(sol.x, self.value))


# inf: the command itself is not finite (the integrator refuses it); 1e308: a finite command
# whose integration overflows the state within ~200 steps (its kinematics first).
@pytest.mark.parametrize("value", [np.inf, 1e308], ids=["inf-command", "state-overflow"])
def test_a_run_whose_state_is_no_longer_finite_stops_as_a_failed_mission(value):
    scenario = spec.load("q1")
    traj = Simulation(scenario, _Runaway(value)).run(duration=2.0)
    steps = traj.columns["t"].size
    assert traj.stopped.startswith("stopped at t = "), traj.stopped
    assert NORMAL_STEPS <= steps < 400, "the run ends where the state stopped being finite"
    assert np.isfinite(traj.columns["x"]).all(), "every logged state is a finite one"
    assert not traj.complete
    assert judge.judged(traj, scenario.duration, scenario.dt), "a stopped run has a verdict"
    assert not judge.succeeded(traj, judge.evaluate_all(scenario, traj))


def test_a_normal_run_is_not_stopped_and_its_verdict_is_its_criteria():
    scenario = spec.load("q1")
    traj = Simulation(scenario, hqp.ICAT()).run(duration=0.05)
    assert traj.stopped == "" and traj.columns["t"].size == 10
    passing = [{"passed": True}]
    assert judge.succeeded(traj, passing)
    assert not judge.succeeded(dataclasses.replace(traj, stopped="stopped at t = 0 s"), passing)


def test_the_stop_reason_is_kept_in_the_summary_and_the_written_trajectory(tmp_path):
    scenario = spec.load("q1")
    traj = Simulation(scenario, _Runaway(np.inf)).run(duration=0.5)
    summary = summarize(scenario, "icat", traj, wall_time=0.0)
    assert summary["stopped"] == traj.stopped and not summary["passed"] and summary["judged"]
    write_trajectory(traj, tmp_path / "trajectory.csv")
    assert read_trajectory(tmp_path).stopped == traj.stopped


def test_the_benchmark_row_of_a_stopped_run_fails_and_says_why():
    from hqp.bench import metrics
    from hqp.bench.render import _passed_cell

    scenario = spec.load("q1")
    traj = Simulation(scenario, _Runaway(np.inf)).run(duration=0.5)
    row = metrics.run_metrics(traj, scenario)
    assert row["stopped"] == traj.stopped and row["success"] is False
    cell = _passed_cell({"passed": 0, "judged": 1, "errors": 0, "stopped": 1})
    assert cell == "0/1 judged (1 stopped)"
