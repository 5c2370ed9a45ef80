"""Every criterion of every scenario can fail: a variant of the mission that lacks what the
criterion is about (the task removed or silenced, a gain changed, the disturbance scaled, the
damping removed, another shipped variant of the exercise) fails it (docs/fidelity.md).

The shipped missions pass their criteria (the benchmark runs them in full); here each criterion
is evaluated on its variant's run and must *not* pass. A variant is the scenario's YAML dict
edited in code, then validated like any file. Horizons are shortened only where the outcome
cannot depend on them: a variant whose silenced task leaves the state still (gain 0) is in its
final state from the first step, so one second shows the whole run. Runs are shared between
criteria (cached) and use the damped cascade unless the variant is a solver.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import pytest
import yaml
from hqp.scenarios import criteria, spec
from hqp.scenarios.simulator import Simulation, make_solver

Edit = Callable[[dict], None]


# -- edits of a scenario dict ---------------------------------------------------------------------
def drop(*names: str) -> Edit:
    """Remove tasks from the catalogue, the hierarchy, the actions and their triggers."""

    def edit(d: dict) -> None:
        for name in names:
            d["tasks"].pop(name)
        levels = [lvl if isinstance(lvl, list) else [lvl] for lvl in d["hierarchy"]]
        d["hierarchy"] = [kept for lvl in levels if (kept := [n for n in lvl if n not in names])]
        for action in d["actions"]:
            action["tasks"] = [n for n in action["tasks"] if n not in names]
            until = action.get("until") or []
            until = until if isinstance(until, list) else [until]
            action["until"] = [c for c in until if c.get("task") not in names]

    return edit


def param(task: str, **values) -> Edit:
    """Set parameters of one task."""

    def edit(d: dict) -> None:
        d["tasks"][task].update(values)

    return edit


def top(**values) -> Edit:
    """Set top-level fields (transition_time, coordination, ...)."""

    def edit(d: dict) -> None:
        d.update(values)

    return edit


def add_to_action(index: int, *names: str) -> Edit:
    """Add tasks to one action (kept in the unified hierarchy's order)."""

    def edit(d: dict) -> None:
        order = [n for lvl in d["hierarchy"] for n in (lvl if isinstance(lvl, list) else [lvl])]
        tasks = set(d["actions"][index]["tasks"]) | set(names)
        d["actions"][index]["tasks"] = sorted(tasks, key=order.index)

    return edit


@functools.cache
def run(variant: str):
    """The trajectory of a variant of :data:`RUNS` (cached for the session)."""
    name, edit, duration, solver = RUNS[variant]
    path = spec.SCENARIO_DIR / f"{name}.yaml"
    data = yaml.safe_load(path.read_text())
    if edit is not None:
        edit(data)
    scenario = spec.parse(data, path)
    return Simulation(scenario, make_solver(solver)).run(duration)


#: The minimum altitude silenced (no reference, no bias); the vehicle position task silenced.
MA_OFF = param("minimum_altitude", gain=0.0, bias=0.0)
VP_0 = param("vehicle_position", gain=0.0)
#: Q8/Q9: the floating-manipulation tasks already during navigation; the waypoint's attitude
#: pitched by the author's −0.06 rad (his DexROV vehicle goal is rotation(0, −0.06, 0.5)).
ARM_NAVIGATES = add_to_action(0, "joint_limits", "dexterity", "tool_position")
TILTED_GOAL = param("vehicle_position", goal=[-1.94, 10.66, -29.27, 0.0, -0.06, 0.0])

#: variant id -> (scenario, edit or None, horizon s or None = the scenario's, solver)
RUNS: dict[str, tuple[str, Edit | None, float | None, str]] = {
    # templates: the horizontal attitude removed tilts the vehicle; a tool gain of 0 stops it
    "robust-template/no-ha": ("robust-template", drop("horizontal_attitude"), 5.0, "cascade"),
    "robust-template/tool-0": ("robust-template", param("tool_position", gain=0.0), 1.0, "cascade"),
    "dexrov-template/no-ha": ("dexrov-template", drop("horizontal_attitude"), 8.0, "cascade"),
    "dexrov-template/tool-0": ("dexrov-template", param("tool_position", gain=0.0), 1.0, "cascade"),
    # Q1: the shipped variants of the exercise, and a silenced position task
    # (short horizons where the failing value is already reached: the level q1 never tilts,
    # with the horizontal attitude the tilt stays ~0.1 rad, without it the vehicle pitches at
    # 0.3 rad/s and its attitude error is below 1 rad within 10 s)
    "q1": ("q1", None, 1.0, "cascade"),
    "q1-2-no-ha": ("q1-2-no-ha", None, 10.0, "cascade"),
    "q1-2-with-ha": ("q1-2-with-ha", None, 5.0, "cascade"),
    "q1/vp-0": ("q1", VP_0, 1.0, "cascade"),
    "q1-2-no-ha/vp-0": ("q1-2-no-ha", VP_0, 1.0, "cascade"),
    "q1-2-with-ha/vp-0": ("q1-2-with-ha", VP_0, 1.0, "cascade"),
    "q1-3/vp-0": ("q1-3-position-above-ha", VP_0, 1.0, "cascade"),
    # Q2: h_min = 1 against 5/10; the minimum altitude silenced; the position task silenced
    "q2-hmin-1": ("q2-hmin-1", None, None, "cascade"),
    "q2-hmin-5/10s": ("q2-hmin-5", None, 10.0, "cascade"),
    "q2-hmin-1/ma-off": ("q2-hmin-1", MA_OFF, 30.0, "cascade"),
    "q2-hmin-5/ma-off": ("q2-hmin-5", MA_OFF, 1.0, "cascade"),
    "q2-hmin-10/ma-off": ("q2-hmin-10", MA_OFF, 1.0, "cascade"),
    "q2-hmin-1/vp-0": ("q2-hmin-1", VP_0, 1.0, "cascade"),
    "q2-hmin-5/vp-0": ("q2-hmin-5", VP_0, 1.0, "cascade"),
    "q2-hmin-10/vp-0": ("q2-hmin-10", VP_0, 1.0, "cascade"),
    # Q3–Q5: landings that cannot land or cannot leave the waypoint, an unphased switch, the gains
    "q3/alt-0": ("q3", param("altitude", gain=0.0), 1.0, "cascade"),
    "q4/vp-0": ("q4", VP_0, 1.0, "cascade"),
    "q4/unphased": ("q4", top(transition_time=0.005), 10.0, "cascade"),
    "q5/vp-0": ("q5", VP_0, 1.0, "cascade"),
    "q5-gain-medium/vp-0": ("q5-gain-medium", VP_0, 1.0, "cascade"),
    "q5-gain-small/vp-0": ("q5-gain-small", VP_0, 1.0, "cascade"),
    "q5-bias/vp-0": ("q5-bias", VP_0, 1.0, "cascade"),
    "q5": ("q5", None, None, "cascade"),
    "q5-gain-small": ("q5-gain-small", None, None, "cascade"),
    "q5-gain-small/align-0": ("q5-gain-small", param("alignment", gain=0.0), None, "cascade"),
    # Q5.4–Q7: with and without the distance task, null velocity, joint limits, the damping
    "q5-4-no-distance": ("q5-4-no-distance", None, None, "cascade"),
    "q5-4-distance": ("q5-4-distance", None, None, "cascade"),  # = q6's mission
    "q5-4-no-distance/exact": ("q5-4-no-distance", None, None, "cascade-exact"),
    "q7/exact": ("q7", None, None, "cascade-exact"),
    "q5-4-no-distance/no-vnv": ("q5-4-no-distance", drop("vehicle_null_velocity"), 20.0, "cascade"),
    "q6/no-vnv": ("q6", drop("vehicle_null_velocity"), 20.0, "cascade"),
    "q7/no-vnv": ("q7", drop("vehicle_null_velocity"), 20.0, "cascade"),
    "q5-4-no-distance/tool-0": ("q5-4-no-distance", param("tool", gain=0.0), 20.0, "cascade"),
    "q7/tool-0": ("q7", param("tool", gain=0.0), 20.0, "cascade"),
    "q6/align-0": ("q6", param("alignment", gain=0.0), 20.0, "cascade"),
    "q7/align-0": ("q7", param("alignment", gain=0.0), 20.0, "cascade"),
    "q5-4-no-distance/vp-0": ("q5-4-no-distance", VP_0, 1.0, "cascade"),
    "q5-4-distance/vp-0": ("q5-4-distance", VP_0, 1.0, "cascade"),
    "q6/vp-0": ("q6", VP_0, 1.0, "cascade"),
    "q7/vp-0": ("q7", VP_0, 1.0, "cascade"),
    # Q8–Q10 (DexROV)
    "q8": ("q8", None, None, "cascade"),
    "q9": ("q9", None, None, "cascade"),
    "q8/vp-0": ("q8", VP_0, 1.0, "cascade"),
    "q9/vp-0": ("q9", VP_0, 1.0, "cascade"),
    "q10-small/vp-0": ("q10-small", VP_0, 1.0, "cascade"),
    "q10-large/vp-0": ("q10-large", VP_0, 1.0, "cascade"),
    "q8/arm-navigates": ("q8", ARM_NAVIGATES, 10.0, "cascade"),
    "q9/arm-navigates": ("q9", ARM_NAVIGATES, 10.0, "cascade"),
    "q8/tilted-goal": ("q8", TILTED_GOAL, 10.0, "cascade"),
    "q9/tilted-goal": ("q9", TILTED_GOAL, 10.0, "cascade"),
    "q8/tool-0": ("q8", param("tool_position", gain=0.0), 20.0, "cascade"),
    "q9/tool-0": ("q9", param("tool_position", gain=0.0), 20.0, "cascade"),
    "q9/shape-0": ("q9", param("preferred_shape", gain=0.0), 20.0, "cascade"),
    "q8/no-ha": ("q8", drop("horizontal_attitude"), None, "cascade"),
    "q9/no-ha": ("q9", drop("horizontal_attitude"), None, "cascade"),
    "q10-small": ("q10-small", None, None, "cascade"),
    "q10-large": ("q10-large", None, None, "cascade"),
}

#: (scenario, criterion name, variant whose run fails it[, baseline variant for comparisons])
CASES: list[tuple[str, str, str] | tuple[str, str, str, str]] = [
    ("robust-template", "tool approaches the rock at the saturated rate", "robust-template/tool-0"),
    ("robust-template", "stays level", "robust-template/no-ha"),
    ("dexrov-template", "tool closes in at the saturated rate", "dexrov-template/tool-0"),
    ("dexrov-template", "vehicle kept nearly level", "dexrov-template/no-ha"),
    ("q1", "goal position reached", "q1/vp-0"),
    ("q1", "goal attitude reached", "q1/vp-0"),
    ("q1", "stays level", "q1-2-no-ha"),  # the goal attitude no longer level
    ("q1-2-no-ha", "goal position reached", "q1-2-no-ha/vp-0"),
    ("q1-2-no-ha", "goal attitude reached", "q1-2-with-ha"),  # horizontal attitude added
    ("q1-2-no-ha", "pitched to vertical", "q1-2-with-ha"),
    ("q1-2-with-ha", "goal position reached", "q1-2-with-ha/vp-0"),
    ("q1-2-with-ha", "goal attitude NOT reached", "q1-2-no-ha"),  # horizontal attitude removed
    ("q1-2-with-ha", "tilt stays bounded", "q1-2-no-ha"),
    ("q1-2-with-ha", "horizontal attitude NOT fully met either", "q1"),  # no conflict: level goal
    ("q1-3-position-above-ha", "goal position reached", "q1-3/vp-0"),
    ("q1-3-position-above-ha", "goal attitude reached", "q1-2-with-ha"),  # priorities swapped back
    ("q1-3-position-above-ha", "horizontal attitude NOT met", "q1-2-with-ha"),
    ("q2-hmin-1", "clearance never below h_min once reached", "q2-hmin-1/ma-off"),
    ("q2-hmin-1", "goal reached", "q2-hmin-1/vp-0"),
    ("q2-hmin-1", "task not active at first", "q2-hmin-5/10s"),
    ("q2-hmin-5", "clearance never below h_min once reached", "q2-hmin-5/ma-off"),
    ("q2-hmin-5", "goal NOT reached", "q2-hmin-1"),
    ("q2-hmin-5", "travels to above the goal", "q2-hmin-5/vp-0"),
    ("q2-hmin-5", "task active at once", "q2-hmin-1"),
    ("q2-hmin-5", "vehicle climbs at once", "q2-hmin-1"),
    ("q2-hmin-10", "clearance never below h_min once reached", "q2-hmin-10/ma-off"),
    ("q2-hmin-10", "goal NOT reached", "q2-hmin-1"),
    ("q2-hmin-10", "travels to above the goal", "q2-hmin-10/vp-0"),
    ("q2-hmin-10", "task active at once", "q2-hmin-1"),
    ("q2-hmin-10", "vehicle climbs at once", "q2-hmin-1"),
    ("q3", "landing completed", "q3/alt-0"),
    ("q4", "both actions done", "q4/vp-0"),
    ("q4", "smooth switch", "q4/unphased"),
    ("q5", "both actions done", "q5/vp-0"),
    ("q5", "x_v points at the rock at touchdown", "q5-gain-small"),
    ("q5-gain-medium", "both actions done", "q5-gain-medium/vp-0"),
    ("q5-gain-medium", "lands misaligned (x_v misses the rock)", "q5"),
    ("q5-gain-medium", "but has turned part of the way", "q5-gain-small"),
    ("q5-gain-small", "both actions done", "q5-gain-small/vp-0"),
    ("q5-gain-small", "lands misaligned, hardly turned", "q5"),
    ("q5-gain-small", "moves sideways to align, even with the small gain", "q5-gain-small/align-0"),
    ("q5-bias", "both actions done", "q5-bias/vp-0"),
    ("q5-bias", "x_v points at the rock at touchdown", "q5-gain-small"),  # the bias removed
    ("q5-4-no-distance", "tool moves towards the rock", "q5-4-no-distance/tool-0"),
    ("q5-4-no-distance", "landed, then manipulation started", "q5-4-no-distance/vp-0"),
    ("q5-4-no-distance", "rock out of the tool's reach", "q5-4-distance"),  # distance task added
    ("q5-4-no-distance", "vehicle velocity zero during manipulation", "q5-4-no-distance/no-vnv"),
    ("q5-4-no-distance", "arm joint rates stay physical", "q5-4-no-distance/exact"),
    ("q5-4-distance", "landed, then manipulation started", "q5-4-distance/vp-0"),
    ("q5-4-distance", "landed facing the rock", "q6/align-0"),  # q6 is the same mission
    ("q5-4-distance", "tool reaches the rock", "q5-4-no-distance"),  # distance task removed
    ("q5-4-distance", "landed within the arm's reach", "q5-4-no-distance"),
    ("q6", "landed, then manipulation started", "q6/vp-0"),
    ("q6", "landed facing the rock", "q6/align-0"),
    ("q6", "vehicle velocity zero during manipulation", "q6/no-vnv"),
    ("q6", "vehicle does not move", "q6/no-vnv"),
    ("q6", "tool reaches the rock", "q5-4-no-distance"),
    ("q7", "landed, then manipulation started", "q7/vp-0"),
    ("q7", "landed facing the rock", "q7/align-0"),
    ("q7", "vehicle velocity zero during manipulation", "q7/no-vnv"),
    ("q7", "vehicle does not move", "q7/no-vnv"),
    ("q7", "tool reaches the rock", "q7/tool-0"),
    ("q7", "every joint within its limits", "q5-4-distance"),  # = q7 without the joint limits
    ("q7", "arm joint rates stay physical", "q7/exact"),
    ("q8", "waypoint reached, manipulation started", "q8/vp-0"),
    ("q8", "vehicle level during navigation", "q8/tilted-goal"),
    ("q8", "arm still during navigation", "q8/arm-navigates"),
    ("q8", "tool reaches the goal", "q8/tool-0"),
    ("q8", "vehicle never beyond the attitude bound", "q8/no-ha"),
    ("q8-single-phase", "vehicle tilts during the transit", "q8"),  # navigation phase first
    ("q8-single-phase", "arm moves during the transit", "q8"),
    ("q8-single-phase", "dexterity lost on the way", "q8", "q8"),
    ("q9", "waypoint reached, manipulation started", "q9/vp-0"),
    ("q9", "vehicle level during navigation", "q9/tilted-goal"),
    ("q9", "arm still during navigation", "q9/arm-navigates"),
    ("q9", "tool reaches the goal", "q9/tool-0"),
    ("q9", "vehicle never beyond the attitude bound", "q9/no-ha"),
    ("q9", "arm brought to the preferred shape", "q9/shape-0"),
    ("q9", "manipulability kept higher with the shape task", "q8", "q8"),  # shape task removed
    ("q10-small", "waypoint reached, manipulation started", "q10-small/vp-0"),
    ("q10-small", "tool nearly still under the disturbance", "q10-large"),  # disturbance × 5
    ("q10-small", "tool stays at its goal", "q10-large"),
    ("q10-small", "arm joint rates stay physical", "q10-large"),
    ("q10-large", "waypoint reached, manipulation started", "q10-large/vp-0"),
    ("q10-large", "tool no longer held still", "q10-small"),  # disturbance ÷ 5
]


def _criterion(scenario: str, name: str) -> criteria.Criterion:
    matches = [c for c in spec.load(scenario).criteria if c.name == name]
    assert len(matches) == 1, f"{scenario}: no single criterion named {name!r}"
    return matches[0]


@pytest.mark.filterwarnings("ignore:All-NaN slice", "ignore:Mean of empty slice")
@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}: {c[1]} <- {c[2]}")
def test_criterion_fails_on_a_variant_lacking_what_it_checks(case):
    scenario, name, variant, *baseline = case
    criterion = _criterion(scenario, name)
    result = criterion.evaluate(run(variant), run(baseline[0]) if baseline else None)
    assert result["judged"]
    assert not result["passed"], f"{name!r} passed on {variant!r}: value {result['value']:.4g}"


def test_every_criterion_has_a_failing_variant():
    covered = {(c[0], c[1]) for c in CASES}
    shipped = {(n, c.name) for n in spec.scenario_names() for c in spec.load(n).criteria}
    assert shipped == covered, f"missing: {sorted(shipped - covered)}; stale: {covered - shipped}"
