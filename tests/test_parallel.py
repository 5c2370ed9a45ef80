"""Benchmark at scale: --jobs and Dask give the numbers of one process; resume; report rebuild."""

from __future__ import annotations

import csv
import json
import os

import numpy as np
import pytest
from hqp.bench import execution, parallel, results, store
from hqp.bench.rebuild import render_report as run_report
from hqp.bench.runner import run_bench
from hqp.bench.solvers import BenchError

import hqp
from hqp.cli import main

#: Shipped scenarios on a 0.2 s horizon: a landing (altitude sensor) and Q10 (coordination and
#: its disturbance, two solves per step); figures only where a test is about them.
SCENARIOS = ["q3", "q10-small"]
SOLVERS = ["icat", "cascade:quadprog"]
SETTINGS = dict(
    scenarios=SCENARIOS,
    solver_names=SOLVERS,
    quick=True,
    duration=0.2,
    stacks=2,
    progress=False,
    plots=False,
)
#: Columns (CSV) and trajectory columns that hold measured times, which differ run to run.
TRAJECTORY_TIMES = {"kinematics_time", "task_time", "solve_time", "step_time"}


def is_timing(column: str) -> bool:
    return results.is_timing(column)


def untimed_rows(out) -> list[dict]:
    with open(out / "results.csv") as f:
        return [{k: v for k, v in row.items() if not is_timing(k)} for row in csv.DictReader(f)]


#: The optimality gaps come from re-solving each step with a reference backend (proxqp, Eigen),
#: whose last bits vary from one *process* to another (memory alignment picks the SIMD path),
#: even at --jobs 1: robust-template's gaps of ~1e-21 were seen to differ in the 9th digit
#: between two fresh processes. Gaps are differences of squared residuals; below this absolute
#: value they are rounding, not optimality (docs/scale.md).
GAP_ROUNDING = 1e-15


def is_gap(column: str) -> bool:
    return column.startswith(("gap_", "opt_first_gap"))


def assert_same_runs(a, b) -> None:
    """Same CSV rows apart from timing columns (gaps: to rounding), bit-identical trajectories."""
    rows_a, rows_b = untimed_rows(a), untimed_rows(b)
    assert [r.keys() for r in rows_a] == [r.keys() for r in rows_b]
    for ra, rb in zip(rows_a, rows_b, strict=True):
        assert {k: v for k, v in ra.items() if not is_gap(k)} == {
            k: v for k, v in rb.items() if not is_gap(k)
        }
        for k in filter(is_gap, ra):
            assert (ra[k] == rb[k]) or abs(float(ra[k]) - float(rb[k])) <= GAP_ROUNDING, k
    for sc in SCENARIOS:
        for solver in SOLVERS:
            ta = store.load(a, sc, solver).trajectory
            tb = store.load(b, sc, solver).trajectory
            assert ta is not None and tb is not None
            assert set(ta.columns) == set(tb.columns)
            for name, column in ta.columns.items():
                if name not in TRAJECTORY_TIMES:
                    np.testing.assert_array_equal(column, tb.columns[name], err_msg=name)
            assert ta.completed_at == tb.completed_at


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("jobs1")
    run_bench(out, jobs=1, **SETTINGS)
    return out


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as c:
        yield c.scheduler_address


def test_two_local_workers_give_the_rows_and_trajectories_of_one_process(serial, tmp_path):
    result = run_bench(tmp_path, jobs=2, **SETTINGS)
    assert "2 local worker processes" in result.executor
    assert_same_runs(serial, tmp_path)
    # the rows come out in scenario × solver order, whatever order the runs finished in
    assert [(r["scenario"], r["solver"]) for r in untimed_rows(tmp_path)] == [
        (sc, s) for sc in SCENARIOS for s in SOLVERS
    ]


def test_a_dask_cluster_gives_the_rows_and_trajectories_of_one_process(serial, cluster, tmp_path):
    result = run_bench(tmp_path, scheduler=cluster, **SETTINGS)
    assert result.executor.startswith("Dask scheduler")
    assert_same_runs(serial, tmp_path)


def test_an_interrupted_benchmark_resumes_with_only_the_unfinished_pairs(
    serial, tmp_path, monkeypatch
):
    calls = []

    def interrupted(task, tick=None):
        if len(calls) == 3:
            raise KeyboardInterrupt
        calls.append((task.scenario.name, task.solver))
        return runner_run_pair(task, tick)

    runner_run_pair = execution.run_pair
    monkeypatch.setattr(execution, "run_pair", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_bench(tmp_path, jobs=1, **SETTINGS)
    assert not (tmp_path / "results.csv").exists()
    first = list(calls)
    calls.clear()
    result = run_bench(tmp_path, jobs=1, resume=True, **SETTINGS)
    assert result.resumed == 3
    assert calls == [p for p in ((sc, s) for sc in SCENARIOS for s in SOLVERS) if p not in first]
    assert_same_runs(serial, tmp_path)


def test_resume_refuses_stored_runs_of_other_settings(serial, tmp_path):
    run_bench(tmp_path, jobs=1, **{**SETTINGS, "scenarios": ["q3"]})
    with pytest.raises(BenchError, match="horizon"):
        run_bench(tmp_path, resume=True, **{**SETTINGS, "scenarios": ["q3"], "duration": 0.1})
    with pytest.raises(BenchError, match="opt_every"):
        run_bench(tmp_path, resume=True, opt_every=3, **{**SETTINGS, "scenarios": ["q3"]})


def test_bench_report_rebuilds_report_and_figures_from_the_stored_runs(serial, tmp_path):
    for name in ("report.md", "results.csv", "optimality.csv", "summary.json"):
        (tmp_path / name).write_bytes((serial / name).read_bytes())
    (tmp_path / "runs").mkdir()
    for path in (serial / "runs").iterdir():
        (tmp_path / "runs" / path.name).write_bytes(path.read_bytes())
    original = (serial / "report.md").read_text()
    (tmp_path / "report.md").unlink()
    assert main(["bench", "report", str(tmp_path), "--no-plots"]) == 0
    assert (tmp_path / "report.md").read_text() == original
    assert (tmp_path / "results.csv").read_text() == (serial / "results.csv").read_text()
    # with figures: drawn from the stored trajectories, linked from the report
    report = run_report(tmp_path, plots=True).read_text()
    figures = {p.name for p in (tmp_path / "figures").iterdir()}
    assert {"compare_q3.png", "compare_q10-small.png", "step_time.png"} <= figures
    assert "figures/compare_q3.png" in report


def test_bench_report_says_what_is_missing(serial, tmp_path):
    with pytest.raises(BenchError, match="no stored benchmark"):
        run_report(tmp_path)
    summary = json.loads((serial / "summary.json").read_text())
    assert summary["executor"] == "in process (--jobs 1)"


@pytest.mark.parametrize("jobs", [0, -1, 1.5, "two"])
def test_jobs_must_be_a_whole_number_of_at_least_one(jobs, tmp_path):
    with pytest.raises(BenchError, match="--jobs"):
        run_bench(tmp_path / "out", jobs=jobs, **SETTINGS)
    assert not (tmp_path / "out").exists()  # checked before anything ran or was written


@pytest.mark.parametrize(
    ("address", "problem"),
    [
        ("foo://host:1", "not a scheduler address"),
        ("127.0.0.1", "not a scheduler address"),
        ("tcp://127.0.0.1:1", "nothing answers"),
    ],
)
def test_a_bad_scheduler_address_is_a_clear_error(address, problem, tmp_path, capsys):
    pytest.importorskip("distributed")
    with pytest.raises(BenchError, match=problem):
        run_bench(tmp_path, scheduler=address, **SETTINGS)
    assert not (tmp_path / "runs").exists()
    assert main(["bench", "--quick", "--scheduler", address, "--out", str(tmp_path)]) == 2
    assert "--scheduler" in capsys.readouterr().err


def test_an_out_that_is_a_file_is_refused_before_any_run(tmp_path):
    path = tmp_path / "file"
    path.write_text("x")
    with pytest.raises(BenchError, match="not a folder"):
        run_bench(path, **SETTINGS)
    assert isinstance(BenchError("x"), hqp.HqpError)


def test_local_workers_run_with_single_threaded_blas(monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "7")
    monkeypatch.delenv("MKL_NUM_THREADS", raising=False)
    pool = parallel.LocalPool(2)
    try:
        envs = [r for _, r in pool.run(_thread_env, [None, None])]
    finally:
        pool.close()
    for env in envs:
        assert all(env[k] == "1" for k in parallel.SINGLE_THREAD_ENV)
        assert env["blas_threads"] == [1] * len(env["blas_threads"])
    # this process's environment is the user's again
    assert os.environ["OMP_NUM_THREADS"] == "7" and "MKL_NUM_THREADS" not in os.environ


def _thread_env(_):
    from threadpoolctl import threadpool_info

    env = {k: os.environ.get(k) for k in parallel.SINGLE_THREAD_ENV}
    env["blas_threads"] = [p["num_threads"] for p in threadpool_info()]
    return env


def test_a_sweep_gives_the_same_rows_in_process_and_on_dask(cluster, tmp_path):
    from hqp.bench.sweep import run_sweep

    settings = dict(
        samples=2,
        seed=3,
        vary=["start.position=0.3", "altitude_noise=0.05"],
        solver_names=SOLVERS,
        duration=0.1,
        progress=False,
        plots=False,
    )
    run_sweep("q3", tmp_path / "local", **settings)
    run_sweep("q3", tmp_path / "dask", scheduler=cluster, **settings)
    assert untimed_rows(tmp_path / "local") == untimed_rows(tmp_path / "dask")
    assert len(untimed_rows(tmp_path / "dask")) == 4


def test_a_stored_trajectory_keeps_the_task_parameters_json_can_hold(tmp_path):
    from hqp.bench.pairs import PairOutcome, Record
    from hqp.scenarios.simulator import Trajectory

    traj = Trajectory(
        columns={"t": np.arange(3.0)},
        action_names=["a"],
        # a task's private cache keyed by tuples (joint_limits) is not a parameter
        task_params={"jl": {"gain": 0.5, "goal": np.ones(3), "_selections": {(0, 7): np.eye(2)}}},
        completed_at=[1.0],
        complete=False,
    )
    store.save(tmp_path, PairOutcome(Record("s", "icat", {"error": ""}), traj))
    loaded = store.load(tmp_path, "s", "icat").trajectory
    assert loaded.task_params == {"jl": {"gain": 0.5, "goal": [1.0, 1.0, 1.0]}}
    np.testing.assert_array_equal(loaded.columns["t"], traj.columns["t"])
