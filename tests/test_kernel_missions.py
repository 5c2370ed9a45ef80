"""The compiled kernel answers the exercises' steps itself (issue #9: the fast path is the path).

A kernel that raises or cannot certify a level hands the whole solve to the numpy reference:
the answer stays right (issue #8) but the step is ~10× slower, and ``Solution.fallbacks`` says
so. Over the first second of every shipped exercise no step may need that.
"""

import numpy as np
import pytest
from hqp.bench import solvers
from hqp.scenarios import spec
from hqp.scenarios.simulator import Simulation

#: Simulated seconds per exercise: the start of every mission (its first action and, for the
#: short ones, a transition), ~200 steps each.
HORIZON = 1.0


@pytest.mark.parametrize("name", spec.scenario_names())
def test_the_kernel_answers_every_step_without_the_reference(name):
    scenario = spec.load(name)
    traj = Simulation(scenario, solvers.make("cascade:quadprog")).run(HORIZON)
    fallbacks = np.asarray(traj.columns["fallbacks"])
    assert fallbacks.size > 0
    assert fallbacks.sum() == 0, f"{name}: {int(fallbacks.sum())} levels answered by the reference"
