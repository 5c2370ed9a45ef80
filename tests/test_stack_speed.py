"""``python -m hqp.bench.stack_speed`` and its parts report what issue #9 asks (structure only:
which rows, columns and methods; no timing is asserted)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hqp.bench import mission_speed, stack_speed, yardstick
from hqp.bench.stack_speed import uvms_like_stack

import hqp


class _Counting:
    """A solver counting its calls; raises on a stack whose first task is named ``bad``."""

    def __init__(self):
        self.inner = hqp.CascadeQP("quadprog")
        self.calls = 0

    def solve(self, levels):
        self.calls += 1
        if levels[0][0].name == "bad":
            raise RuntimeError("bad stack")
        return self.inner.solve(levels)


def test_daqp_ratio_times_every_stack_alike_and_counts_a_failing_one():
    pytest.importorskip("daqp")
    bad = [[hqp.Equality(np.eye(2), np.ones(2), name="bad")]]
    stacks = [uvms_like_stack(0, levels=3), bad, uvms_like_stack(1, levels=3)]
    solver = _Counting()
    d = yardstick.daqp_ratio(solver, stacks, repeats=2)
    assert d["available"] and d["n"] == 2 and d["failures"] == 1
    # one untimed first solve, 2 per good stack; the failing stack stops at its first call
    assert solver.calls == 1 + 2 * 2 + 1
    assert d["ratio"] == pytest.approx(d["solve_median_us"] / d["daqp_median_us"])
    assert d["solve_median_us"] <= d["solve_p95_us"] and d["daqp_median_us"] <= d["daqp_p95_us"]
    assert d["daqp_not_optimal"] in (0, 1, 2)


def test_first_call_builds_once_and_solves_once():
    built = []

    def make():
        built.append(_Counting())
        return built[-1]

    w = yardstick.first_call(make, uvms_like_stack(0, levels=2))
    assert set(w) == {"build_s", "first_solve_s"} and all(v >= 0 for v in w.values())
    assert len(built) == 1 and built[0].calls == 1


def test_scaling_table_covers_levels_1_to_30_at_13_and_13_20_30_50_variables_at_8():
    table = stack_speed.scaling_table(repeats=1, quick=True, stacks=1)
    points = [(r["levels"], r["n"]) for r in table["rows"]]
    expected = {(L, 13) for L in range(1, 31)} | {(8, n) for n in (13, 20, 30, 50)}
    assert len(points) == len(set(points)) and set(points) == expected
    assert {"cascade (numba, warm)", "icat (numba)", "daqp hierarchical"} <= set(table["methods"])
    assert not set(stack_speed.REFERENCES) & set(table["methods"])  # --quick: no numpy
    for r in table["rows"]:
        assert r["median_us"].keys() == set(table["methods"])
        assert all(v > 0 for v in r["median_us"].values())
    assert table["per_level_us"].keys() == set(table["methods"])
    assert all(math.isfinite(v) for v in table["per_level_us"].values())
    assert set(stack_speed.REFERENCES) <= set(stack_speed.SCALING_METHODS)  # the full table


def test_stack_table_and_warm_up_cover_every_method_against_daqp():
    rows = stack_speed.stacks_table(n_stacks=1, repeats=1, levels=3)
    assert [r["method"] for r in rows] == list(stack_speed.FACTORIES)
    yard = next(r for r in rows if r["method"] == stack_speed.YARDSTICK)
    assert yard["ratio"] == 1.0
    for r in rows:
        assert r["median_us"] <= r["p95_us"] and r["ratio"] > 0
    warm = stack_speed.warm_up()
    assert warm.keys() == stack_speed.FACTORIES.keys()
    assert all(w.keys() == {"build_s", "first_solve_s"} for w in warm.values())


def test_mission_speed_reports_whole_step_solve_warm_up_and_daqp_ratio(capsys):
    pytest.importorskip("daqp")
    rows = mission_speed.report_missions(["q6"], duration=0.05, repeats=1, daqp_stacks=3)
    assert [r["solver"] for r in rows] == list(mission_speed.SOLVERS)
    for r in rows:
        assert r["steps"] == 10
        for part in mission_speed.PARTS:
            assert 0 < r["median_us"][part] <= r["p95_us"][part]
        assert r["warmup_first_solve_s"] > 0 and r["warmup_build_s"] >= 0
        assert r["daqp_ratio"] == pytest.approx(r["daqp_solve_median_us"] / r["daqp_median_us"])
    assert [r["step_ratio"] for r in rows][::2] == [1.0, 1.0]  # the references
    mission_speed.print_missions(rows)
    assert capsys.readouterr().out.count("| q6 |") == 4
