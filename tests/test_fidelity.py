"""The report's own task definitions, and one activation band for both solvers (docs/fidelity.md).

* Every inequality task's QP bound acts exactly where its iCAT activation is non-zero: free
  (infinite) where the activation is 0, iCAT's reference where it is 1, finite and on the
  permissive side of the reference in between, and continuous across the band's outer edge.
* The minimum-altitude task is the report's (Q2.2) and the preferred shape has seven rows (Q9.2).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from hqp.scenarios import schema, spec
from hqp.scenarios import tasks as T

NV = 13
ROCK = np.array([12.2025, 37.3748, -39.886])


def _ctx(kin, altitude=np.inf, model=None):
    return T.Context(t=0.0, kin=kin, model=model, altitude=altitude)


def _pose(x=0.0, y=0.0, z=-30.0, roll=0.0, pitch=0.0, yaw=0.0):
    """The vehicle kinematics the tasks read: ``wRv``, ``wTv`` and the pose ``η``."""
    wRv = T.rot(roll, pitch, yaw)
    wTv = np.eye(4)
    wTv[:3, :3], wTv[:3, 3] = wRv, [x, y, z]
    return SimpleNamespace(wRv=wRv, wTv=wTv, eta=np.array([x, y, z, roll, pitch, yaw]))


def _manipulability(mu):
    return _ctx(SimpleNamespace(manipulability=mu, manipulability_jacobian=np.ones(NV)))


def _tilt(phi):
    return _ctx(_pose(roll=phi))


def _altitude(a):
    return _ctx(SimpleNamespace(altitude_jacobian=np.eye(NV)[9]), altitude=a)


def _alignment(theta):
    # the vehicle 1.5 m west of the rock, x_v yawed by theta from the direction to it
    return _ctx(_pose(x=ROCK[0] - 1.5, y=ROCK[1], yaw=theta))


def _distance(r):
    return _ctx(_pose(x=ROCK[0] - r, y=ROCK[1]))


#: task, the state variable's range (sweeping the band and beyond), context builder, side
BANDED = {
    "manipulability": (T.Manipulability("m", NV), (0.0, 0.1), _manipulability, "lower"),
    "horizontal_attitude": (T.HorizontalAttitude("h", NV), (0.001, 0.2), _tilt, "upper"),
    "minimum_altitude": (T.MinimumAltitude("a", NV, h_min=1.0), (0.2, 3.0), _altitude, "lower"),
    "alignment_to_target": (
        T.AlignmentToTarget("t", NV, target=ROCK.tolist()),
        (0.001, 0.3),
        _alignment,
        "upper",
    ),
    "distance_to_target": (
        T.DistanceToTarget("d", NV, target=ROCK.tolist()),
        (0.5, 2.0),
        _distance,
        "upper",
    ),
}


def _bound(row, side):
    return row.lower if side == "lower" else row.upper


@pytest.mark.parametrize("name", sorted(BANDED))
def test_qp_bound_acts_exactly_where_the_icat_activation_does(name):
    task, (lo, hi), context, side = BANDED[name]
    saw = {"off": 0, "on": 0, "band": 0}
    for x in np.linspace(lo, hi, 401):
        row, _ = task.evaluate(context(x))
        a, b, r = float(row.activation[0]), float(_bound(row, side)[0]), float(row.reference[0])
        if a == 0.0:
            saw["off"] += 1
            assert np.isinf(b), f"{name}: bound {b} at x = {x} where iCAT's activation is 0"
        elif a == 1.0:
            saw["on"] += 1
            assert b == pytest.approx(r, abs=1e-12), f"{name}: at full activation bound = reference"
        else:
            saw["band"] += 1
            assert np.isfinite(b)
            assert (b <= r) if side == "lower" else (b >= r)  # more permissive than iCAT's target
    assert min(saw.values()) > 0, f"{name}: the sweep must cover off, band and full activation"


@pytest.mark.parametrize("name", sorted(BANDED))
def test_qp_bound_relaxes_continuously_towards_the_band_edge(name):
    """Approaching the edge where the activation vanishes, the bound runs off to ±∞ (no jump
    from a finite value to 'free')."""
    task, (lo, hi), context, side = BANDED[name]
    xs = np.linspace(lo, hi, 4001)
    acts = np.array([task.evaluate(context(x))[0].activation[0] for x in xs])
    inside = np.flatnonzero((acts > 0) & (acts < 1))
    edge = inside[np.argmin(acts[inside])]  # the in-band sample with the smallest activation
    row, _ = task.evaluate(context(xs[edge]))
    magnitude = abs(float(_bound(row, side)[0]))
    assert magnitude > 10 * abs(float(row.reference[0])) + 1e-3


def test_joint_limit_bounds_use_each_limits_own_band():
    model = SimpleNamespace(jlmin=np.full(7, -1.0), jlmax=np.full(7, 1.0))
    task = T.JointLimits("jl", NV, gain=0.5, delta=0.1)
    q = np.array([-1.0, -0.95, -0.5, 0.0, 0.5, 0.95, 1.0])  # at, in, out of each band
    row, _ = task.evaluate(_ctx(SimpleNamespace(q=q), model=model))
    assert np.isinf(row.upper[:5]).all() and np.isinf(row.lower[2:]).all()  # free off-band
    assert row.lower[0] == pytest.approx(0.5 * (0.0 - q[0]))  # at jlmin: iCAT's reference
    assert row.upper[6] == pytest.approx(0.5 * (0.0 - q[6]))  # at jlmax: iCAT's reference
    assert np.isfinite(row.lower[1]) and row.lower[1] < 0.5 * (0.0 - q[1])
    assert np.isfinite(row.upper[5]) and row.upper[5] > 0.5 * (0.0 - q[5])


def test_minimum_altitude_is_the_reports_task():
    """Report Q2.2 and its author's code: ẋ = 0.2(h_min − a) + 1, activation over
    [h_min, h_min + 0.5]; below h_min the QP asks for the same climb rate."""
    task = T.MinimumAltitude("ma", NV, h_min=5.0)
    for a in (2.85, 4.0, 5.0, 5.2, 5.5, 7.0):
        row, _ = task.evaluate(_altitude(a))
        assert row.reference[0] == pytest.approx(0.2 * (5.0 - a) + 1.0)
        expected = 1.0 if a <= 5.0 else (0.0 if a >= 5.5 else None)
        if expected is not None:
            assert row.activation[0] == pytest.approx(expected)
    row, _ = task.evaluate(_altitude(4.0))
    assert row.lower[0] == pytest.approx(1.2)


def test_q2_files_use_the_reports_minimum_altitude():
    for h in (1, 5, 10):
        _, params = spec.load(f"q2-hmin-{h}").tasks["minimum_altitude"]
        task = T.MinimumAltitude("ma", NV, **params)
        assert (task.gain, task.bias, task.delta, task.buffer) == (0.2, 1.0, 0.5, 0.0)


def test_preferred_shape_tracks_all_seven_joints_as_the_report_defines_it():
    _, params = spec.load("q9").tasks["preferred_shape"]
    task = T.PreferredArmShape("pas", NV, **params)
    q = np.zeros(7)
    row, err = task.evaluate(_ctx(SimpleNamespace(q=q), model=SimpleNamespace(q_pref=None)))
    np.testing.assert_array_equal(row.J, np.hstack([np.eye(7), np.zeros((7, 6))]))
    np.testing.assert_allclose(
        row.target, 0.2 * np.array([-0.0031, 1.2586, 0.0128, -1.2460, 0, 0, 0])
    )


LANDING = """\
name: stuck-landing
title: "a landing that cannot land (altitude gain 0)"
robot: robust
duration: 0.5
quick_duration: 0.1
start: {eta: [10.5, 37.5, -38.0, 0.0, -0.06, 0.5]}
tasks:
  horizontal_attitude: {type: horizontal_attitude}
  altitude: {type: altitude, gain: 0.0}
hierarchy: [horizontal_attitude, altitude]
actions:
  - {name: landing, tasks: [horizontal_attitude, altitude], until: {task: altitude, below: 0.1}}
criteria:
  - {name: landing completed, metric: actions_completed, above: 0.5, why: the trigger fires}
  - {name: goal, metric: final_altitude, below: 0.1, why: landed}
"""


def test_hqp_run_exits_nonzero_when_the_mission_fails_and_zero_when_not_judged(tmp_path, capsys):
    from hqp.cli import main

    path = tmp_path / "stuck.yaml"
    path.write_text(LANDING)
    assert main(["run", str(path), "--solver", "cascade", "--out", str(tmp_path / "a")]) == 1
    assert "FAIL" in capsys.readouterr().out
    quick = ["run", str(path), "--solver", "cascade", "--out", str(tmp_path / "b"), "--quick"]
    assert main(quick) == 0
    assert "NOT JUDGED" in capsys.readouterr().out


def test_reached_at_is_when_a_final_criterion_starts_to_hold_for_good():
    from hqp.scenarios.criteria import Criterion

    t = np.arange(6) * 1.0
    e = np.array([3.0, 0.5, 2.0, 0.4, 0.3, 0.2])  # below 1 for good from t = 3
    traj = SimpleNamespace(columns={"t": t, schema.task_value("x"): e}, action_names=["a"])
    c = Criterion("x", "final_error", "below", 1.0, task="x")
    assert c.reached_at(traj) == 3.0
    assert np.isnan(Criterion("x", "final_error", "below", 0.1, task="x").reached_at(traj))
    assert np.isnan(Criterion("x", "max_error", "below", 5.0, task="x").reached_at(traj))


def test_a_comparison_without_its_baseline_run_is_not_judged():
    from hqp.scenarios.criteria import Criterion

    traj = SimpleNamespace(columns={"t": np.arange(3.0), "manipulability": np.array([3, 2, 1.0])})
    c = Criterion("c", "min_manipulability", "above", 0.0, baseline="q8")
    result = c.evaluate(traj)
    assert not result["judged"] and not result["passed"] and np.isnan(result["value"])
    base = SimpleNamespace(columns={"t": np.arange(3.0), "manipulability": np.array([2, 2, 2.0])})
    assert c.evaluate(traj, base)["value"] == pytest.approx(-1.0)


def test_q9_shape_task_changes_the_vehicle_path_but_not_the_manipulability_as_reported():
    """Report Q9.3, the same mission with (q9) and without (q8) the seven-joint shape task:
    the vehicle ends elsewhere (reproduced), and the smallest manipulability during
    manipulation is *lower* with the task (the report's finding is not reproduced; q9's
    description and docs/fidelity.md say why)."""
    from test_criteria_can_fail import run

    with_shape, without = run("q9"), run("q8")
    final = [np.array([tr.columns[k][-1] for k in ("x", "y", "z")]) for tr in (with_shape, without)]
    assert np.linalg.norm(final[0] - final[1]) > 0.1
    comparison = next(c for c in spec.load("q9").criteria if c.baseline == "q8")
    result = comparison.evaluate(with_shape, without)
    assert result["judged"] and result["value"] < 0.0
