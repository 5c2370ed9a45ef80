"""Success criteria: named metrics of a trajectory compared with a threshold.

A criterion reads ``metric`` (optionally restricted to one ``action`` and/or to
``after ≤ t < before``, and for task metrics to one ``task``), and passes when the value is
``below`` or ``above`` its threshold. Criteria are the same for every solver; a failed
criterion is reported, never adjusted.

A criterion with a ``baseline`` (a scenario name) is a **comparison**: its value is the
metric of this run minus the same metric of the baseline mission run with the same solver on
the same horizon (:func:`evaluate_all` runs it); without the baseline run it is *not judged*
(value NaN, not passed).

Two facts beside the verdict (docs/fidelity.md):

* :meth:`Criterion.reached_at` — for the ``final_*`` metrics, the first time from which the
  per-step value meets the threshold until the end of the selection: "goal reached at t".
* :func:`judged` — criteria speak of the whole mission, so a run on a shortened horizon (the
  quick bench, ``hqp run --quick``) that neither covered the scenario's duration nor
  completed its mission is *not judged*: its values are shown, its verdict is not. A run the
  simulator *stopped* (``Trajectory.stopped``: its state left the doubles) is judged, and
  fails (:func:`succeeded`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .measures import METRICS, SERIES

__all__ = ["METRICS", "SERIES", "Criterion", "judged", "succeeded"]

#: Relative slack when deciding that a run covered its scenario's horizon (one step of 5 ms
#: is lost to rounding of ``duration / dt``).
HORIZON_SLACK_STEPS = 1


@dataclass(frozen=True)
class Criterion:
    name: str
    metric: str
    op: str  # "below" or "above"
    threshold: float
    task: str | None = None
    action: str | None = None
    after: float | None = None
    before: float | None = None
    why: str = ""
    baseline: str | None = None  # scenario name: the value is this run's minus the baseline's

    def value(self, traj, baseline_traj=None) -> float:
        """The metric on ``traj`` (minus its value on ``baseline_traj`` for a comparison)."""
        value = float(METRICS[self.metric](traj, self))
        if self.baseline is None:
            return value
        if baseline_traj is None:
            return float("nan")
        return value - float(METRICS[self.metric](baseline_traj, self))

    def passes(self, value: float) -> bool:
        return bool(value < self.threshold if self.op == "below" else value > self.threshold)

    def evaluate(self, traj, baseline_traj=None) -> dict:
        value = self.value(traj, baseline_traj)
        judged = self.baseline is None or baseline_traj is not None
        return {
            "name": self.name,
            "metric": self.metric,
            "task": self.task,
            "action": self.action,
            "after": self.after,
            "before": self.before,
            "baseline": self.baseline,
            "value": value,
            "op": self.op,
            "threshold": self.threshold,
            "passed": judged and self.passes(value),
            "judged": judged,
            "reached_at": self.reached_at(traj),
            "why": self.why,
        }

    def reached_at(self, traj) -> float:
        """First time (s) from which a ``final_*`` criterion's per-step value meets the
        threshold up to the end of the selection; NaN for other metrics, for comparisons, or
        when the value does not meet it at the end."""
        series = SERIES.get(self.metric)
        if series is None or self.baseline is not None:
            return float("nan")
        t, values = series(traj, self)
        if t.size == 0:
            return float("nan")
        ok = values < self.threshold if self.op == "below" else values > self.threshold
        if not ok[-1]:
            return float("nan")
        failing = np.flatnonzero(~ok)
        return float(t[0] if failing.size == 0 else t[failing[-1] + 1])


def judged(traj, duration: float, dt: float) -> bool:
    """Whether a run's verdict counts: it covered the scenario's ``duration`` (s), its mission
    completed, or the simulator stopped it (a state that is not finite ends the mission)."""
    steps = traj.columns["t"].size
    covered = steps + HORIZON_SLACK_STEPS >= int(round(duration / dt))
    return bool(traj.complete or traj.stopped or covered)


def succeeded(traj, results: list[dict]) -> bool:
    """A run's verdict from its criteria ``results``: every one passed, and the simulator did
    not stop the run (a stopped run fails whatever its criteria read on the steps it had)."""
    return all(r["passed"] for r in results) and not traj.stopped
