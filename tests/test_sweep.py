"""Monte-Carlo sweeps: seeded samples, variations that act, Wilson intervals, resume, report."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from hqp.bench import sampling, sweep, sweep_store
from hqp.bench.solvers import BenchError
from hqp.bench.sweep_report import render_sweep, success_table, wilson_interval
from hqp.robots import pose_from_eta
from hqp.scenarios import spec
from hqp.scenarios.simulator import Simulation
from hqp.scenarios.tasks import TASK_TYPES

from hqp.cli import main

SOLVERS = ["icat", "cascade:quadprog"]
#: Every variation on, q3 (landing with the altitude sensor) on a 0.2 s horizon.
VARY = [
    "start.position=[0.4,0.3,0.2]",
    "start.yaw=0.1",
    "start.q=0.05",
    "gains=0.3",
    "disturbance.amplitude=[0.05,0.2]",
    "altitude_noise=0.03",
    "seafloor_offset=0.4",
]
CAMPAIGN = dict(
    samples=3, seed=7, vary=VARY, solver_names=SOLVERS, duration=0.2, progress=False, plots=False
)


def untimed(out) -> list[dict]:
    with open(out / "results.csv") as f:
        return [
            {k: v for k, v in r.items() if not (k.endswith("_us") or k == "wall_s")}
            for r in csv.DictReader(f)
        ]


@pytest.fixture(scope="module")
def variations():
    section, _ = sampling.merge({}, VARY)
    return sampling.parse(section, "test")


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    sweep.run_sweep("q3", out, **CAMPAIGN)
    return out


# -- Wilson intervals ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    # Newcombe (1998), Statistics in Medicine 17:857, Table I, method 3 (Wilson score)
    [
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0, 0.1611),
        (1, 29, 0.0061, 0.1718),
    ],
)
def test_wilson_interval_matches_the_published_values(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(low, abs=5e-5) and hi == pytest.approx(high, abs=5e-5)
    # and the closed form (z = 1.959964 for 95 %)
    z, p = 1.959963984540054, k / n
    centre, half = p + z * z / (2 * n), z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    assert (lo, hi) == pytest.approx(
        ((centre - half) / (1 + z * z / n), (centre + half) / (1 + z * z / n)), abs=1e-12
    )


def test_success_table_counts_successes_and_errors_per_solver():
    rows = [
        {
            "sample": i,
            "solver": s,
            "success": ok,
            "error": "" if ok or i else "boom",
            "pass_landed": ok,
        }
        for i, (s, ok) in enumerate(
            [("a", True), ("a", False), ("b", True), ("a", True), ("b", False)]
        )
    ]
    table = success_table({"solvers": ["a", "b"]}, rows)
    assert [(t["solver"], t["runs"], t["successes"]) for t in table] == [("a", 3, 2), ("b", 2, 1)]
    assert table[0]["ci95_low"] < 2 / 3 < table[0]["ci95_high"]
    assert table[0]["rate_pass_landed"] == pytest.approx(2 / 3)


# -- sampling -----------------------------------------------------------------------------------
def test_a_sample_depends_on_seed_and_index_only(variations):
    sc = spec.load("q3")
    a = sampling.draw(variations, 7, 5, sc)
    for i in (0, 9, 3):  # drawing others first changes nothing
        sampling.draw(variations, 7, i, sc)
    b = sampling.draw(variations, 7, 5, sc)
    assert np.array_equal(a.d_position, b.d_position) and a.gain_factors == b.gain_factors
    assert not np.array_equal(a.d_position, sampling.draw(variations, 7, 6, sc).d_position)
    assert not np.array_equal(a.d_position, sampling.draw(variations, 8, 5, sc).d_position)
    # a quantity's stream does not depend on what else varies
    only_position = sampling.parse({"start": {"position": [0.4, 0.3, 0.2]}}, "test")
    assert np.array_equal(sampling.draw(only_position, 7, 5, sc).d_position, a.d_position)


def test_draws_stay_within_their_ranges(variations):
    sc = spec.load("q3")
    for i in range(50):
        s = sampling.draw(variations, 1, i, sc)
        assert np.all(np.abs(s.d_position) <= [0.4, 0.3, 0.2])
        assert abs(s.d_yaw) <= 0.1 and abs(s.floor_offset) <= 0.4
        assert all(0.7 <= f <= 1.3 for f in s.gain_factors.values())
        assert 0.05 <= s.amplitude <= 0.2
        assert s.direction[2] == 0 and np.linalg.norm(s.direction) == pytest.approx(1.0)


def test_every_variation_acts_on_the_simulated_run(variations):
    sc = spec.load("q3")
    base = Simulation(sc, sweep.solvers.make("icat"))
    sim = sampling.SweepSimulation(sc, sweep.solvers.make("icat"), variations, 7, 2)
    s = sim.sample
    a, b = base.run(0.1).columns, sim.run(0.1).columns
    np.testing.assert_allclose([b[k][0] for k in ("x", "y", "z")], sc.eta0[:3] + s.d_position)
    assert b["yaw"][0] == pytest.approx(sc.eta0[5] + s.d_yaw)
    assert 0 < np.max(np.abs(sim.d_q)) <= 0.05
    # the floor is shifted: clearance at the (shifted) start
    expected = base.seafloor.clearance(sc.eta0[:3] + s.d_position) - s.floor_offset
    assert b["clearance"][0] == pytest.approx(expected)
    assert a["clearance"][0] != pytest.approx(b["clearance"][0])
    # the altitude reading carries the first draw of the sample's noise stream
    clean = sim.sensor.measure(pose_from_eta(sim.scenario.eta0))[1]
    noise = sampling.stream(7, 2, "altitude_noise").normal(0.0, 0.03)
    assert b["altitude"][0] == pytest.approx(clean + noise, abs=1e-12)
    # gains scaled, and the current is logged as the applied disturbance
    for name, factor in s.gain_factors.items():
        default = TASK_TYPES[sc.tasks[name][0]].defaults["gain"]
        assert sim.tasks[name].gain == pytest.approx(default * factor)
    t = b["t"]
    current = s.amplitude * np.sin(2 * np.pi * variations.frequency * t)
    np.testing.assert_allclose(b["dvx"], current * s.direction[0], atol=1e-12)
    assert np.all(a["dvx"] == 0)


def test_bad_sweep_keys_name_the_file_and_the_key(tmp_path):
    with pytest.raises(spec.ScenarioError, match=r"q3.yaml: sweep.start.pose: unknown key"):
        sweep.campaign("q3", vary=["start.pose=1"])
    with pytest.raises(spec.ScenarioError, match=r"sweep.gains: .* < 1"):
        sweep.campaign("q3", vary=["gains=1.5"])
    with pytest.raises(spec.ScenarioError, match=r"sweep.altitude_noise: must be ≥ 0"):
        sweep.campaign("q3", vary=["altitude_noise=-1"])
    with pytest.raises(spec.ScenarioError, match="KEY=VALUE"):
        sweep.campaign("q3", vary=["gains"])
    with pytest.raises(BenchError, match="--samples"):
        sweep.campaign("q3", samples=0)


# -- campaigns ----------------------------------------------------------------------------------
def test_a_campaign_writes_one_row_per_sample_and_solver(campaign):
    rows = untimed(campaign)
    assert [(r["sample"], r["solver"]) for r in rows] == [
        (str(i), s) for i in range(3) for s in SOLVERS
    ]
    for column in (
        "success",
        "crit_landing_completed",
        "pass_landing_completed",
        "clearance_margin",
        "joint_margin",
        "time_to_complete_s",
        "p_dx",
        "p_floor_offset",
    ):
        assert column in rows[0]
    # a sample is the same for every solver (paired comparison)
    assert rows[0]["p_dx"] == rows[1]["p_dx"] and rows[0]["p_dx"] != rows[2]["p_dx"]
    with open(campaign / "success.csv") as f:
        success = list(csv.DictReader(f))
    assert [r["solver"] for r in success] == SOLVERS and success[0]["runs"] == "3"
    report = (campaign / "report.md").read_text()
    assert "Wilson interval" in report and "Paired comparison" in report


def test_an_interrupted_campaign_continues_where_it_stopped(campaign, tmp_path, monkeypatch):
    calls = []
    original = sweep.run_sample

    def interrupted(task):
        if len(calls) == 4:
            raise KeyboardInterrupt
        calls.append((task.index, task.solver))
        return original(task)

    monkeypatch.setattr(sweep, "run_sample", interrupted)
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep("q3", tmp_path, **CAMPAIGN)
    with open(tmp_path / sweep_store.ROWS, "a") as f:
        f.write('{"sample": 2, "solver": "ic')  # a write cut by the interruption
    # reading skips the partial line and leaves the file alone (a campaign may be writing it)
    assert len(sweep_store.read_rows(tmp_path)) == 4
    assert (tmp_path / sweep_store.ROWS).read_bytes().endswith(b'"solver": "ic')
    calls.clear()
    with pytest.raises(BenchError, match="--resume"):
        sweep.run_sweep("q3", tmp_path, **CAMPAIGN)
    with pytest.raises(BenchError, match="seed"):
        sweep.run_sweep("q3", tmp_path, **{**CAMPAIGN, "seed": 8}, resume=True)
    sweep.run_sweep("q3", tmp_path, **CAMPAIGN, resume=True)
    assert calls == [(2, "icat"), (2, "cascade:quadprog")]
    assert untimed(tmp_path) == untimed(campaign)


def test_sweep_report_rebuilds_the_outputs_from_the_stored_rows(campaign, tmp_path):
    for name in (sweep_store.MANIFEST, sweep_store.ROWS):
        (tmp_path / name).write_bytes((campaign / name).read_bytes())
    assert main(["sweep", "report", str(tmp_path), "--no-plots"]) == 0
    assert (tmp_path / "report.md").read_text() == (campaign / "report.md").read_text()
    assert (tmp_path / "results.csv").read_text() == (campaign / "results.csv").read_text()
    assert (tmp_path / "success.csv").read_text() == (campaign / "success.csv").read_text()
    table = render_sweep(tmp_path, plots=True)
    assert [t["solver"] for t in table] == SOLVERS
    figures = sorted(p.name for p in (tmp_path / "figures").iterdir())
    # q3 has no minimum-altitude task (clearance: the true one); 0.2 s: no run reaches the goal
    assert figures == ["sweep_clearance.png", "sweep_joint_margin.png"]
    assert "figures/sweep_clearance.png" in (tmp_path / "report.md").read_text()
