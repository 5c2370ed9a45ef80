"""Every user mistake on the command line is one clear error line, never a traceback, and is
found before any simulation runs (each test makes a simulation fail loudly if one starts)."""

from __future__ import annotations

import copy

import pytest
import yaml
from hqp.scenarios import simulator

from hqp.cli import main

TINY = {
    "name": "tiny",
    "robot": "robust",
    "duration": 0.05,
    "start": {"eta": [10.5, 37.5, -38.0, 0.0, 0.0, 0.0]},
    "tasks": {"ha": {"type": "horizontal_attitude"}, "alt": {"type": "altitude"}},
    "hierarchy": ["ha", "alt"],
    "actions": [
        {"name": "hold", "tasks": ["ha"], "until": {"time": 0.02}},
        {"name": "land", "tasks": ["ha", "alt"]},
    ],
    "criteria": [{"metric": "final_altitude", "below": 100.0, "action": "land"}],
}


@pytest.fixture(autouse=True)
def no_simulation(monkeypatch):
    """A simulation starting means a mistake was found too late."""

    def fail(*args, **kwargs):
        raise AssertionError("a simulation started before the mistake was reported")

    monkeypatch.setattr(simulator.Simulation, "run", fail)


def _error(capsys, argv: list[str]) -> str:
    """Run ``hqp argv``; it must exit with status 2 and one ``error:`` line, no traceback."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's usage errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err and "error:" in err
    return err.strip().splitlines()[-1]


def _scenario(tmp_path, edit=None):
    data = copy.deepcopy(TINY)
    if edit:
        edit(data)
    path = tmp_path / "mission.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


# ---- scenario files ----------------------------------------------------------------------


def test_a_trigger_on_a_task_not_in_its_action_is_named(tmp_path, capsys):
    path = _scenario(tmp_path, lambda d: d["actions"][0].update(until={"task": "alt", "below": 1}))
    line = _error(capsys, ["run", path, "--out", str(tmp_path / "o")])
    assert "mission.yaml: actions[0].until[0].task:" in line and "'alt'" in line


def test_a_criterion_action_typo_is_found_at_load(tmp_path, capsys):
    path = _scenario(tmp_path, lambda d: d["criteria"][0].update(action="lnad"))
    line = _error(capsys, ["run", path, "--out", str(tmp_path / "o")])
    assert "mission.yaml: criteria[0].action: unknown action 'lnad'" in line
    assert "hold, land" in line


def test_an_unknown_robot_names_the_file_and_key(tmp_path, capsys):
    path = _scenario(tmp_path, lambda d: d.update(robot="nautilus"))
    line = _error(capsys, ["run", path, "--out", str(tmp_path / "o")])
    assert "mission.yaml: robot: unknown robot 'nautilus'" in line and "dexrov, robust" in line


def test_an_unknown_arm_names_the_file_and_key(tmp_path, capsys):
    path = _scenario(tmp_path, lambda d: d.update(arm="octopus"))
    line = _error(capsys, ["run", path, "--out", str(tmp_path / "o")])
    assert "mission.yaml: arm: unknown arm 'octopus'" in line and "panda" in line


def test_an_unknown_scenario_name_lists_the_shipped_ones(tmp_path, capsys):
    line = _error(capsys, ["run", "q66", "--out", str(tmp_path / "o")])
    assert "unknown scenario 'q66'" in line and "q6" in line


def test_a_file_that_is_not_yaml_is_named(tmp_path, capsys):
    path = tmp_path / "broken.yaml"
    path.write_text("tasks: [unclosed\n")
    line = _error(capsys, ["run", str(path), "--out", str(tmp_path / "o")])
    assert "broken.yaml: line 2: cannot read YAML" in line


# ---- hqp run arguments -------------------------------------------------------------------


def test_an_out_folder_under_a_regular_file_is_refused_before_simulating(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    line = _error(capsys, ["run", "q6", "--out", str(tmp_path / "file" / "run")])
    assert "argument --out" in line and "is a file" in line


def test_an_out_folder_that_is_a_regular_file_is_refused(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    line = _error(capsys, ["run", "q6", "--out", str(tmp_path / "file")])
    assert "argument --out" in line and "not a folder" in line


@pytest.mark.parametrize("value", ["-1", "0", "nan", "inf", "soon"])
def test_a_duration_that_is_not_a_positive_number_is_refused(tmp_path, capsys, value):
    line = _error(capsys, ["run", "q6", "--duration", value, "--out", str(tmp_path / "o")])
    assert "argument --duration" in line


@pytest.mark.parametrize("solver", ["lexls", "cascade:nope", "icat:osqp"])
def test_an_unknown_solver_or_backend_is_refused(tmp_path, capsys, solver):
    line = _error(capsys, ["run", "q6", "--solver", solver, "--out", str(tmp_path / "o")])
    assert "argument --solver" in line


# ---- hqp replay arguments ----------------------------------------------------------------


def test_replay_of_a_missing_folder_is_named(tmp_path, capsys):
    line = _error(capsys, ["replay", str(tmp_path / "nowhere")])
    assert "nowhere: no such run folder" in line


def test_replay_of_a_folder_without_a_run_says_what_is_missing(tmp_path, capsys):
    line = _error(capsys, ["replay", str(tmp_path)])
    assert "no summary.json" in line


def test_replay_takes_at_most_two_runs(tmp_path, capsys):
    line = _error(capsys, ["replay", str(tmp_path), str(tmp_path), str(tmp_path)])
    assert "one or two run folders" in line


def test_replay_stride_must_be_positive(tmp_path, capsys):
    line = _error(capsys, ["replay", str(tmp_path), "--stride", "0"])
    assert "argument --stride" in line


def test_replay_out_must_not_be_a_folder(tmp_path, capsys):
    line = _error(capsys, ["replay", str(tmp_path), "--out", str(tmp_path)])
    assert "is a folder" in line


# ---- hqp bench arguments -----------------------------------------------------------------


@pytest.mark.parametrize(
    "argv, option",
    [
        (["--duration", "0"], "--duration"),
        (["--opt-every", "0"], "--opt-every"),
        (["--solvers", "nonsense"], "solver"),
    ],
)
def test_bench_arguments_are_checked_before_running(tmp_path, capsys, argv, option):
    line = _error(capsys, ["bench", "--quick", "--scenarios", "q1", "--out", str(tmp_path), *argv])
    assert option in line


def test_bench_out_under_a_regular_file_is_refused(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    line = _error(capsys, ["bench", "--quick", "--out", str(tmp_path / "file" / "r")])
    assert "argument --out" in line and "is a file" in line
