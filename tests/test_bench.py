"""The benchmark harness on a tiny two-action scenario: rows, columns, outputs and errors."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from hqp.bench import metrics, optimality, results, solvers, speed_table, timing, verdict
from hqp.bench.report import render_report
from hqp.bench.runner import BASE_COLUMNS, run_bench
from hqp.scenarios import spec

import hqp
from hqp.cli import main

#: Q4's structure on a 0.4 s horizon; the first action ends on a timer so a transition happens.
TINY = """\
name: tiny
title: "tiny: Q4 structure, 0.4 s"
robot: robust
duration: 0.4
quick_duration: 0.2
start:
  eta: [8.5, 38.5, -36.0, 0.0, -0.06, 0.5]
transition_time: 0.1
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
"""

SOLVERS = ["icat", "cascade-exact:quadprog"]
REQUIRED_COLUMNS = [
    "scenario",
    "solver",
    "success",
    "time_to_complete_s",
    "clearance_margin",
    "joint_margin",
    "max_tilt",
    "jump_max",
    "jump_transition_max",
    "peak_linear",
    "peak_angular",
    "step_median_us",
    "step_p95_us",
    "step_max_us",
    "solve_median_us",
    "solve_p95_us",
    "solve_max_us",
    "opt_lex_optimal_pct",
    "crit_first_action_done",
    "pass_level",
    "t_done_navigation",
    "final_value_vehicle_position",
    "gap_L2_mean",
    "gap_L2_max",
]


@pytest.fixture(scope="module")
def tiny_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenario") / "tiny.yaml"
    path.write_text(TINY)
    return path


@pytest.fixture(scope="module")
def bench(tiny_path, tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    result = run_bench(
        out,
        scenarios=[str(tiny_path)],
        solver_names=SOLVERS,
        opt_every=2,
        plots=True,
        progress=False,
        stacks=8,
    )
    return result, out


def _rows(out):
    with open(out / "results.csv") as f:
        return list(csv.DictReader(f))


def test_one_row_per_scenario_and_solver(bench):
    _, out = bench
    rows = _rows(out)
    assert [(r["scenario"], r["solver"]) for r in rows] == [("tiny", s) for s in SOLVERS]
    for r in rows:
        assert r["error"] == ""
        assert int(r["steps"]) == 80  # 0.4 s at dt = 5 ms, the landing never finishes
        assert r["pass_first_action_done"] == "true"
        assert float(r["t_done_navigation"]) == pytest.approx(0.1, abs=1e-9)


def test_results_columns(bench):
    _, out = bench
    header = list(_rows(out)[0])
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    assert not missing, missing
    assert header[: len(BASE_COLUMNS[:2])] == ["scenario", "solver"]


def test_metrics_values_are_sensible(bench):
    _, out = bench
    rows = {r["solver"]: r for r in _rows(out)}
    for r in rows.values():
        assert 0 < float(r["step_median_us"]) <= float(r["step_max_us"])
        assert float(r["solve_median_us"]) <= float(r["step_median_us"])
        assert float(r["jump_transition_max"]) >= 0
        assert int(r["opt_skipped_transition"]) > 0  # the 0.1 s window is excluded
        assert int(r["opt_sampled"]) > 0
    # the undamped cascade is exact: it matches the independent reference at every sampled step
    cascade = rows["cascade-exact:quadprog"]
    if "proxqp" in hqp.available_backends():
        assert cascade["opt_reference"].startswith("cascade:proxqp")
    assert float(cascade["opt_lex_optimal_pct"]) == 100.0
    assert rows["icat"]["opt_reference"].startswith("cascade:quadprog")


def test_report_and_figures(bench):
    result, out = bench
    text = (out / "report.md").read_text()
    headings = ("## Aggregate", "## Speed targets", "## Speed per exercise",
                "## Where the time goes", "### tiny")  # fmt: skip
    for heading in headings:
        assert heading in text
    assert "**Verdict**" in text and "hqp bench" in text and "SGM" in text
    for backend in hqp.cli.backend_versions():
        assert backend in text
    assert (out / "figures" / "compare_tiny.png").stat().st_size > 10_000
    assert (out / "figures" / "step_time.png").exists()
    with open(out / "optimality.csv") as f:
        levels = list(csv.DictReader(f))
    assert {r["level"] for r in levels} >= {"L2", "norm"}
    assert result.breakdown["methods"].keys() == set(SOLVERS)


def test_unknown_solver_is_a_clear_error(tiny_path, tmp_path):
    with pytest.raises(solvers.UnknownSolverError, match="valid solvers: icat"):
        run_bench(tmp_path, scenarios=[str(tiny_path)], solver_names=["nope"], progress=False)
    with pytest.raises(hqp.HqpError, match="not installed"):
        solvers.canonical("cascade:no-such-backend")
    assert not (tmp_path / "results.csv").exists()


def test_unknown_scenario_is_a_clear_error(tmp_path):
    with pytest.raises(spec.ScenarioError, match="unknown scenario 'no-such-exercise'"):
        run_bench(tmp_path, scenarios=["no-such-exercise"], solver_names=["icat"], progress=False)


def test_cli_errors_exit_2(tiny_path, tmp_path, capsys):
    code = main(["bench", "--scenarios", "no-such-exercise", "--out", str(tmp_path)])
    assert code == 2
    assert "hqp: error: unknown scenario" in capsys.readouterr().err
    code = main(
        ["bench", "--scenarios", str(tiny_path), "--solvers", "gurobi", "--out", str(tmp_path)]
    )
    assert code == 2
    assert "unknown solver 'gurobi'" in capsys.readouterr().err


def test_cli_runs(tiny_path, tmp_path, capsys):
    args = ["bench", "--quick", "--scenarios", str(tiny_path), "--solvers", "icat"]
    code = main(args + ["--out", str(tmp_path), "--no-plots", "--no-progress"])
    assert code == 0
    rows = _rows(tmp_path)
    assert len(rows) == 1 and rows[0]["mode"] == "quick" and int(rows[0]["steps"]) == 40
    assert "Solve ÷ DAQP hierarchical on the same stacks" in capsys.readouterr().out
    assert "hqp bench --quick" in (tmp_path / "report.md").read_text()


def test_solver_names():
    assert solvers.canonical("cascade") == "cascade:quadprog"
    if "proxqp" in hqp.available_backends():
        assert solvers.canonical("cascade:proxsuite") == "cascade:proxqp"
    default = solvers.default_solvers().solvers
    assert default[0] == "icat"
    installed = set(hqp.available_backends())
    for backend in ("osqp", "proxqp", "daqp", "quadprog"):
        assert (f"cascade:{backend}" in default) == (backend in installed)


def test_probe_and_helpers():
    levels, expected = solvers.probe_hierarchy()
    x = hqp.CascadeQP("quadprog").solve(levels).x
    np.testing.assert_allclose(x, expected, atol=1e-8)
    assert solvers.probe_backend("quadprog") is None
    assert metrics.shifted_geometric_mean([10.0, 10.0]) == pytest.approx(10.0)
    assert metrics.shifted_geometric_mean([0.0, 30.0], shift=10.0) == pytest.approx(10.0)
    assert optimality.meaningful(1e-6, 0.0) and not optimality.meaningful(1e-9, 0.0)


def test_report_is_rebuilt_from_the_stored_files(bench):
    _, out = bench
    original = (out / "report.md").read_text()
    (out / "report.md").unlink()
    render_report(out)
    assert (out / "report.md").read_text() == original


def test_a_folder_without_results_is_a_clear_error(tmp_path):
    with pytest.raises(hqp.HqpError, match="not a benchmark folder"):
        render_report(tmp_path)


def test_every_results_column_has_a_documented_unit_and_meaning(bench):
    _, out = bench
    header = list(_rows(out)[0])
    documented = json.loads((out / "results.schema.json").read_text())["columns"]
    assert [c["name"] for c in documented] == header
    assert all(c["description"] for c in documented), [
        c for c in documented if not c["description"]
    ]
    levels = json.loads((out / "optimality.schema.json").read_text())["columns"]
    with open(out / "optimality.csv") as f:
        assert [c["name"] for c in levels] == next(csv.reader(f))
    units = {c["name"]: c["unit"] for c in documented}
    assert units["step_median_us"] == "µs" and units["clearance_margin"] == "m"


def test_stored_rows_read_back_with_their_types(bench):
    result, out = bench
    stored = results.load(out)
    for mine, back in zip(result.records, stored.records, strict=True):
        assert back.row["success"] is mine.row["success"]
        assert back.row["steps"] == mine.row["steps"]
        assert back.row["step_median_us"] == pytest.approx(mine.row["step_median_us"], rel=1e-8)
        np.testing.assert_array_equal(back.step_time, mine.step_time)
    assert "fallbacks" in stored.records[0].row


def _row(solver, **values):
    base = {"solver": solver, "method": "icat" if solver == "icat" else "cascade", "error": ""}
    return {**base, **values}


def test_verdict_names_the_winner_on_success_and_ties_within_tolerance(tiny_path):
    sc = spec.load(tiny_path)
    passes = {f"pass_{metrics.slug(c.name)}": True for c in sc.criteria}
    fails = {**passes, "pass_level": False}
    icat = _row("icat", success=False, step_median_us=500.0, solve_median_us=300.0, **fails)
    cas = _row("cascade:quadprog", success=True, step_median_us=502.0, solve_median_us=250.0,
               **passes)  # fmt: skip
    lines = verdict.verdict(sc, icat, cas, [icat, cas])
    assert lines[0] == "**Verdict**: better — the cascade (`cascade:quadprog`) on success."
    assert any("only the cascade" in x and "'level'" in x for x in lines)
    assert any(x.startswith("**Speed**: equal") for x in lines)  # 2 µs < verdict.SPEED
    faster = {**icat, "step_median_us": 200.0}
    lines = verdict.verdict(sc, faster, cas, [faster, cas])
    assert "iCAT on speed" in lines[0]


def test_better_respects_its_named_tolerance():
    tol = verdict.Tolerance(1.0, 0.0)
    assert verdict.better(10.0, 10.9, True, tol) == 0
    assert verdict.better(10.0, 11.1, True, tol) == 1
    assert verdict.better(10.0, 11.1, False, tol) == -1
    assert verdict.better(math.nan, 1.0, True, tol) is None


class _Timed:
    """A solution reporting its own level times and active sets (as hqp.Solution does)."""

    def __init__(self, n):
        self.level_times = [1e-5 * (k + 1) for k in range(n)]
        self.active_sets = [np.array([0, 2])] * n


class _SelfTiming:
    backend, transitions = "fake", "blend"

    def solve(self, levels):
        return _Timed(len(levels))


def test_the_time_breakdown_reads_the_solvers_own_level_times():
    levels, _ = solvers.probe_hierarchy()

    class Scenario:
        hierarchy = [["bound"], ["sum"], ["conflict"]]

    out = timing.breakdown([levels] * 3, ["fake"], lambda name: _SelfTiming(), Scenario())
    m = out["methods"]["fake"]
    assert out["levels"] == [1, 2, 3]
    assert m["level_us"] == pytest.approx({1: 10.0, 2: 20.0, 3: 30.0})
    assert m["active_rows"] == {1: 2.0, 2: 2.0, 3: 2.0}
    assert math.isnan(m["norm_us"]) and m["failures"] == 0


#: What every run of ``hqp bench`` reports about speed (issue #9, deliverable 6).
SPEED_COLUMNS = ["step_median_us", "step_p95_us", "solve_median_us", "solve_p95_us",
                 "warmup_build_s", "warmup_first_solve_s", "warmup_s", "daqp_stacks",
                 "daqp_solve_median_us", "daqp_solve_p95_us", "daqp_median_us", "daqp_p95_us",
                 "daqp_ratio"]  # fmt: skip


def test_every_run_reports_step_solve_warm_up_and_the_ratio_to_daqp_hierarchical(bench):
    _, out = bench
    for r in _rows(out):
        values = {k: float(r[k]) for k in SPEED_COLUMNS}  # a missing column raises KeyError
        assert all(math.isfinite(v) and v > 0 for v in values.values()), values
        for prefix in ("step", "solve", "daqp_solve", "daqp"):
            assert values[f"{prefix}_median_us"] <= values[f"{prefix}_p95_us"]
        ratio = values["daqp_solve_median_us"] / values["daqp_median_us"]
        assert values["daqp_ratio"] == pytest.approx(ratio, rel=1e-6)
        assert values["warmup_build_s"] + values["warmup_first_solve_s"] <= values["warmup_s"]
        assert 1 < values["daqp_stacks"] <= int(r["steps"])


def test_the_warm_up_run_is_not_part_of_the_step_times(bench):
    result, out = bench
    stored = results.read_step_times(out / "step_times.parquet")
    for rec in result.records:
        assert rec.step_time.size == rec.solve_time.size == rec.row["steps"] == 80
        assert stored[(rec.scenario, rec.solver)][0].size == 80


def test_the_report_shows_the_speed_of_every_run_with_its_daqp_ratio(bench, capsys):
    result, out = bench
    text = (out / "report.md").read_text()
    section = text.split("## Speed per exercise")[1].split("\n## ")[0]
    for rec in result.records:
        line = next(x for x in section.splitlines() if x.startswith(f"| tiny | `{rec.solver}` |"))
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert len(cells) == len(speed_table.HEADER)
        assert cells[-1] == f"{rec.row['daqp_ratio']:.2f}×"
        assert cells[2] == f"{rec.row['step_median_us']:.0f} / {rec.row['step_p95_us']:.0f}"
    assert "JIT / import warm-up" in section and "median over exercises" in section
    speed_table.main([str(out)])
    printed = capsys.readouterr().out
    assert all(f"`{s}`" in printed for s in SOLVERS)
    speed_table.main([str(out), "--by-exercise"])
    lines = capsys.readouterr().out.splitlines()
    assert lines[2].startswith("| tiny |") and lines[2].count("×") == len(SOLVERS)


def test_the_compiled_kernel_reports_its_per_level_times_and_status(bench):
    from hqp import _clock

    result, out = bench
    kernel = result.breakdown["methods"]["cascade-exact:quadprog"]
    times = [*kernel["level_us"].values(), kernel["norm_us"]]
    if _clock.COUNTER:  # timed inside the kernel (hqp/_clock.py); the driver is in "other"
        assert all(0 < t < kernel["total_us"] for t in times) and kernel["other_us"] > 0
    else:  # no cycle counter read on this architecture: no level times
        assert all(math.isnan(t) for t in times)
    assert kernel["status"].keys() == kernel["level_us"].keys()  # and every level's status
    for shares in kernel["status"].values():
        assert set(shares) <= {"closed-form", "active-set", "locked"}
        assert sum(shares.values()) == pytest.approx(1.0)
    paths = kernel["paths"]
    assert paths["solves"] == paths.get("numba", 0) + paths.get("fallback", 0) > 0
    assert "path (solves)" in (out / "report.md").read_text()
    assert results.load(out).breakdown["methods"]["icat"]["status"].keys() == set(
        result.breakdown["levels"]
    )
