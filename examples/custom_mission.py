"""A mission built in Python, with a task type of our own (docs/tasks.md, scenario-format.md)."""

import numpy as np
from hqp.scenarios.tasks import TASK_TYPES, UVMSTask

from hqp import scenarios


class Depth(UVMSTask):
    """Hold the depth z = target: J = world-z velocity row, ẋ = gain(target − z)."""

    defaults = {"target": -38.0, "gain": 0.5}

    def evaluate(self, ctx, phase=1.0):
        J = np.asarray(ctx.kin.altitude_jacobian, float).reshape(1, -1)
        z = float(ctx.kin.wTv[2, 3])
        error = abs(self.target - z)
        return self._equality(J, [self.gain * (self.target - z)], [1.0], phase), error


TASK_TYPES["depth"] = Depth

MISSION = {
    "name": "dive-then-turn",
    "robot": "robust",
    "duration": 8.0,
    "start": {"eta": [10.5, 37.5, -36.0, 0.0, 0.0, 0.0]},
    "tasks": {
        "ha": {"type": "horizontal_attitude"},
        "depth": {"type": "depth", "target": -37.0},
        "heading": {
            "type": "vehicle_position",
            "goal": [10.5, 37.5, -37.0, 0, 0, 1.0],
            "components": "angular",
        },
    },
    "hierarchy": ["ha", "depth", "heading"],
    "actions": [
        {"name": "dive", "tasks": ["ha", "depth"], "until": {"task": "depth", "below": 0.05}},
        {"name": "turn", "tasks": ["ha", "depth", "heading"]},
    ],
    "criteria": [
        {"name": "dived", "metric": "actions_completed", "above": 0.5},
        {
            "name": "depth held while turning",
            "metric": "max_error",
            "task": "depth",
            "action": "turn",
            "after": 7.0,
            "below": 0.05,
        },
    ],
}

if __name__ == "__main__":
    result = scenarios.run(scenarios.parse(MISSION, "dive-then-turn.yaml"), solver="cascade")
    print("passed:", result.passed, "| action end times:", result.summary["action_end_times"])
    yaw = result.column("yaw")
    print(f"yaw {yaw[0]:.2f} -> {yaw[-1]:.2f} rad")
    assert result.passed
