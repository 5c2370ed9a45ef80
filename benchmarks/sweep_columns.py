"""What a sweep reports on: its confidence level and the distributions it draws (one place for
the tables of :mod:`.sweep_markdown` and the figures of :mod:`.sweep_report`)."""

from __future__ import annotations

import numpy as np

#: Confidence level of the Wilson intervals on success rates.
CONFIDENCE = 0.95
#: The distributions drawn, as (column, axis label, file stem). The clearance is the margin to
#: the minimum-altitude task's h_min (benchmarks.metrics) when the scenario has that task, else
#: the smallest true clearance.
DISTRIBUTIONS = (
    ("clearance_margin", "clearance margin to h_min (m)", "sweep_clearance"),
    ("min_clearance", "min clearance to the floor (m)", "sweep_clearance"),
    ("joint_margin", "joint-limit margin (rad)", "sweep_joint_margin"),
    ("time_to_complete_s", "time to goal (s)", "sweep_time_to_goal"),
)


def values(rows, solver, column) -> np.ndarray:
    """The sweep rows' ``column`` for ``solver`` as floats (NaN where absent)."""
    v = [r.get(column) for r in rows if r["solver"] == solver]
    return np.array([np.nan if x is None else float(x) for x in v], dtype=float)
