"""The ROBUST vehicle with a Franka Panda: tool to a goal, vehicle held still (docs/robots.md)."""

import numpy as np

# gain 1/s: the 0.16 m initial error decays as e^(−t), to ~1 mm after 5 s; 1 cm fails an arm
# that cannot follow (a singular or limit-blocked Panda).
from hqp import robots, scenarios

model = robots.load("robust", arm="panda")
eta = [10.5, 37.5, -38.0, 0.0, 0.0, 0.0]
q0 = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8])  # a bent, non-singular Panda pose
tool = model.kinematics(np.array(eta), q0).wTt[:3, 3]
goal = tool + [0.1, 0.05, -0.1]

mission = {
    "name": "panda-reach",
    "robot": "robust",
    "arm": "panda",
    "duration": 5.0,
    "start": {"eta": eta, "q": q0.tolist()},
    "tasks": {
        "still": {"type": "vehicle_null_velocity"},
        "limits": {"type": "joint_limits"},
        "tool": {
            "type": "tool_position",
            "gain": 1.0,
            "goal_position": goal.tolist(),
            "goal_rpy": robots.matrix_to_rpy(
                model.kinematics(np.array(eta), q0).wTt[:3, :3]
            ).tolist(),
        },
    },
    "hierarchy": ["still", "limits", "tool"],
    "actions": [{"name": "reach", "tasks": ["still", "limits", "tool"]}],
    "criteria": [
        {"name": "tool reaches the goal", "metric": "final_error", "task": "tool", "below": 0.01},
        {"name": "vehicle still", "metric": "vehicle_displacement", "below": 1e-6},
        {"name": "joints within limits", "metric": "joint_limit_margin", "above": 0.0},
    ],
}

if __name__ == "__main__":
    result = scenarios.run(scenarios.parse(mission, "panda-reach.yaml"), solver="cascade")
    for c in result.criteria:
        print(f"{c['name']}: {c['value']:.3g} -> {'ok' if c['passed'] else 'FAIL'}")
    assert result.passed
