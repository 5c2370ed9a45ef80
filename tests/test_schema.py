"""The trajectory schema: one definition of the logged columns, written with units, read back."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from hqp.scenarios import report, schema, spec
from hqp.scenarios.simulator import Simulation
from hqp.scenarios.solvers import make_solver, parse

import hqp

#: Q4's structure on 0.3 s; the first action ends on a timer, so the action column changes.
TINY = """\
name: tiny
robot: robust
duration: 0.3
start:
  eta: [8.5, 38.5, -36.0, 0.0, -0.06, 0.5]
transition_time: 0.05
tasks:
  minimum_altitude: {type: minimum_altitude, h_min: 1.0}
  horizontal_attitude: {type: horizontal_attitude}
  vehicle_position: {type: vehicle_position, goal: [10.5, 37.5, -38.0, 0.0, -0.06, 0.5]}
  altitude: {type: altitude}
hierarchy: [minimum_altitude, horizontal_attitude, vehicle_position, altitude]
actions:
  - name: navigation
    tasks: [minimum_altitude, horizontal_attitude, vehicle_position]
    until: {time: 0.1}
  - name: landing
    tasks: [horizontal_attitude, altitude]
    until: {task: altitude, below: 0.1}
criteria:
  - {name: first action done, metric: actions_completed, above: 0.5}
  - {name: level, metric: max_tilt, below: 0.1}
  - {name: landed, metric: final_error, task: altitude, below: 5.0}
"""
UNITS = {"", "1", "s", "m", "rad", "m/s", "rad/s"}
KINDS = {"time", "state", "command", "disturbance", "sensor", "tool", "action", "activation"}
KINDS |= {"task", "timing", "count"}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenario") / "tiny.yaml"
    path.write_text(TINY)
    sc = spec.load(path)
    return sc, Simulation(sc, make_solver("cascade")).run()


def test_the_simulator_logs_exactly_the_schema_columns_in_order(run):
    _, traj = run
    assert schema.names(traj.column_schema()) == list(traj.columns)


def test_every_column_has_a_known_unit_and_kind(run):
    _, traj = run
    for col in traj.column_schema():
        assert col.unit in UNITS, col
        assert col.kind in KINDS, col
        assert col.description, col
    units = {c.name: c.unit for c in traj.column_schema()}
    assert units["value_minimum_altitude"] == "m" and units["value_horizontal_attitude"] == "rad"
    assert units["qdot1"] == "rad/s" and units["vx"] == "m/s" and units["step_time"] == "s"


def test_accessors_name_the_logged_columns(run):
    _, traj = run
    n = schema.arm_joints(traj.columns)
    assert n == 7
    assert schema.command_matrix(traj.columns).shape == (traj.columns["t"].size, n + 6)
    assert schema.tasks(traj.columns) == list(traj.task_kinds)
    assert all(schema.task_value(t) in traj.columns for t in traj.task_kinds)


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_a_written_trajectory_reads_back_to_the_same_criteria(run, tmp_path, fmt):
    sc, traj = run
    path = report.write_trajectory(traj, report.trajectory_path(tmp_path, fmt))
    back = report.read_trajectory(tmp_path)
    assert list(back.columns) == list(traj.columns)
    rtol = 1e-9 if fmt == "csv" else 0.0  # CSV keeps 10 significant digits, Parquet float64
    for name, values in traj.columns.items():
        np.testing.assert_allclose(back.columns[name], values, rtol=rtol, atol=0, err_msg=name)
    assert back.completed_at == traj.completed_at and back.action_names == traj.action_names
    for c in sc.criteria:
        assert c.evaluate(back)["value"] == pytest.approx(c.evaluate(traj)["value"], rel=1e-9)
    assert path.stat().st_size > 0


def test_the_csv_names_actions_and_carries_units_next_to_it(run, tmp_path):
    _, traj = run
    path = report.write_trajectory(traj, tmp_path / "trajectory.csv")
    header, first, *rest = path.read_text().splitlines()
    action = header.split(",").index("action")
    assert first.split(",")[action] == "navigation"
    assert rest[-1].split(",")[action] == "landing"
    sidecar = json.loads((tmp_path / "trajectory.schema.json").read_text())
    assert [c["name"] for c in sidecar["columns"]] == header.split(",")
    assert all("unit" in c and "kind" in c for c in sidecar["columns"])


def test_parquet_is_smaller_than_csv_for_a_long_run(run, tmp_path):
    _, short = run
    # 100 × the tiny run's steps (6000): Parquet's fixed overhead no longer dominates
    traj = dataclasses.replace(
        short, columns={k: np.tile(v, 100) for k, v in short.columns.items()}
    )
    csv_size = report.write_trajectory(traj, tmp_path / "trajectory.csv").stat().st_size
    pq_size = report.write_trajectory(traj, tmp_path / "trajectory.parquet").stat().st_size
    assert pq_size < csv_size


def test_reading_a_folder_without_a_trajectory_is_a_clear_error(tmp_path):
    with pytest.raises(hqp.HqpError, match="no trajectory"):
        report.read_trajectory(tmp_path)
    with pytest.raises(hqp.HqpError, match="unknown trajectory format"):
        report.trajectory_path(tmp_path, "xlsx")


def test_a_trajectory_that_does_not_match_its_schema_is_a_clear_error(run, tmp_path):
    _, traj = run
    path = report.write_trajectory(traj, tmp_path / "trajectory.csv")
    header, *rows = path.read_text().splitlines()
    path.write_text("\n".join([header.replace("tilt", "tilt_deg"), *rows]) + "\n")
    with pytest.raises(hqp.HqpError, match="columns differ from its schema"):
        report.read_trajectory(path)
    (tmp_path / "trajectory.schema.json").unlink()
    with pytest.raises(hqp.HqpError, match="no trajectory.schema.json"):
        report.read_trajectory(path)


def test_the_summary_names_the_solver_with_its_backend(run):
    sc, traj = run
    summary = report.summarize(sc, "cascade", traj, 0.0)
    assert summary["solver"] == "cascade:quadprog" and summary["backend"] == "quadprog"
    assert summary["damping"] > 0
    assert report.summarize(sc, "icat", traj, 0.0)["backend"] == ""


def test_solver_names_are_parsed_once():
    assert parse("cascade").label == "cascade:quadprog"
    assert parse("cascade-exact:quadprog").damping == 0.0
    assert parse("icat").method == "icat" and parse("icat").backend is None
    with pytest.raises(hqp.ConfigurationError, match="unknown solver 'lqr'"):
        parse("lqr")
    with pytest.raises(hqp.UnknownBackendError):
        parse("cascade:no-such-backend")


def _documented_units() -> dict[str, str]:
    """Column (or family: q1, qdot1, activation_<task>, value_<task>) → unit, from the table of
    docs/outputs.md."""
    text = (Path(__file__).resolve().parents[1] / "docs" / "outputs.md").read_text()
    table = text.split("### Trajectory columns", 1)[1].split("\n## ", 1)[0]
    out = {}
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and cells[0].startswith("`"):
            for name in cells[0].strip("`").split():
                out[name] = cells[1]
    return out


def test_docs_give_every_column_with_its_unit(run):
    _, traj = run
    documented = _documented_units()
    n = schema.arm_joints(traj.columns)
    family = {schema.joint(k): "q1" for k in range(1, n + 1)}
    family |= {schema.joint_rate(k): "qdot1" for k in range(1, n + 1)}
    family |= {schema.activation(t): "activation_<task>" for t in traj.task_kinds}
    family |= {schema.task_value(t): "value_<task>" for t in traj.task_kinds}
    for col in traj.column_schema():
        key = family.get(col.name, col.name)
        assert key in documented, f"{col.name} is not in docs/outputs.md"
        if key != "value_<task>":
            assert documented[key] == (col.unit or "–"), col
