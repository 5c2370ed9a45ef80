"""benchmarks/issue_yardstick.py: the whole-step times it reads are those of a whole mission."""

from __future__ import annotations

import numpy as np
from hqp.bench import issue_yardstick
from hqp.scenarios import spec


def test_the_yardstick_reads_every_step_of_the_whole_mission():
    scenario = spec.load("q6")
    steps = issue_yardstick.step_times("q6:cascade")
    assert steps.size == round(scenario.duration / scenario.dt)
    assert np.all(steps > 0) and np.all(steps < 1e6)  # µs: a step is timed, and not in seconds
