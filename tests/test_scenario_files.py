"""Scenario files: every shipped file validates, and malformed files name the file and key."""

import copy

import pytest
import yaml
from hqp.scenarios import spec

BASE = {
    "name": "tiny",
    "robot": "robust",
    "duration": 1.0,
    "start": {"eta": [10.5, 37.5, -38.0, 0.0, 0.0, 0.0]},
    "tasks": {"ha": {"type": "horizontal_attitude"}, "alt": {"type": "altitude"}},
    "hierarchy": ["ha", "alt"],
    "actions": [{"name": "land", "tasks": ["ha", "alt"]}],
    "criteria": [{"metric": "final_altitude", "below": 0.1}],
}


@pytest.mark.parametrize("name", spec.scenario_names())
def test_shipped_scenario_validates(name):
    sc = spec.load(name)
    assert sc.name == name and sc.criteria and sc.actions


def _write(tmp_path, data):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _broken(edit):
    data = copy.deepcopy(BASE)
    edit(data)
    return data


BROKEN = {
    "unknown task": (lambda d: d["tasks"].update(x={"type": "teleport"}), "tasks.x.type"),
    "unknown parameter": (lambda d: d["tasks"]["alt"].update(h_max=2.0), "tasks.alt.h_max"),
    "wrong eta size": (lambda d: d["start"].update(eta=[1.0, 2.0]), "start.eta"),
    "missing field": (lambda d: d.pop("criteria"), "criteria"),
    "unknown hierarchy entry": (lambda d: d["hierarchy"].append("ghost"), "hierarchy[2]"),
    "unknown action task": (lambda d: d["actions"][0]["tasks"].append("ghost"), "actions[0].tasks"),
    "unknown metric": (lambda d: d["criteria"][0].update(metric="vibes"), "criteria[0].metric"),
    "negative duration": (lambda d: d.update(duration=-1), "duration"),
    "trigger on a task not in the action": (
        lambda d: d["actions"][0].update(tasks=["ha"], until={"task": "alt", "below": 0.1}),
        "actions[0].until[0].task",
    ),
    "trigger without a bound": (
        lambda d: d["actions"][0].update(until={"task": "alt"}),
        "actions[0].until[0]",
    ),
    "criterion action typo": (
        lambda d: d["criteria"][0].update(action="lnad"),
        "criteria[0].action",
    ),
    "task metric without a task": (
        lambda d: d["criteria"].append({"metric": "final_error", "below": 0.1}),
        "criteria[1]",
    ),
    "task metric on a task without its parameter": (
        lambda d: d["criteria"].append(
            {"metric": "final_attitude_error", "task": "alt", "below": 0.1}
        ),
        "criteria[1].task",
    ),
    "unknown robot": (lambda d: d.update(robot="nautilus"), "robot"),
    "unknown arm": (lambda d: d.update(arm="octopus"), "arm"),
    "unknown integration": (lambda d: d.update(integration="rk4"), "integration"),
    "duplicate action": (lambda d: d["actions"].append(dict(d["actions"][0])), "actions[1].name"),
    "unknown start field": (lambda d: d["start"].update(nu=[0] * 6), "start.nu"),
    "vector parameter size": (
        lambda d: d["tasks"].update(vp={"type": "vehicle_position", "goal": [1, 2]}),
        "tasks.vp.goal",
    ),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_malformed_scenario_error_names_file_and_key(tmp_path, case):
    edit, key = BROKEN[case]
    with pytest.raises(spec.ScenarioError) as info:
        spec.load(_write(tmp_path, _broken(edit)))
    assert str(info.value).startswith(f"bad.yaml: {key}:")


def test_unknown_scenario_name_lists_the_shipped_ones():
    with pytest.raises(spec.ScenarioError, match="q4"):
        spec.load("no-such-exercise")
