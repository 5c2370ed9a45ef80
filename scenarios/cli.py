"""``hqp list`` and ``hqp run``: the scenarios as runnable missions."""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import hqp

from . import criteria, spec
from .report import summarize, write_trajectory_csv


def add_parser(sub) -> None:
    p = sub.add_parser("list", help="list the scenarios and the solvers")
    p.set_defaults(func=_list)
    p = sub.add_parser("run", help="run one scenario with one solver")
    p.add_argument("scenario", help="scenario name (see `hqp list`) or path to a YAML file")
    p.add_argument("--solver", default="cascade", help="icat | cascade[:BACKEND] (default cascade)")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--plots", action="store_true", help="also write PNG figures")
    p.add_argument("--duration", type=float, help="override the scenario's duration (s)")
    p.add_argument("--quick", action="store_true", help="run the scenario's shortened horizon")
    p.set_defaults(func=_run)


def _list(args: argparse.Namespace) -> int:
    print("scenarios:")
    for name in spec.scenario_names():
        sc = spec.load(name)
        print(f"  {name:<22} {sc.title}")
    solvers = ["icat"] + [f"cascade:{b}" for b in hqp.available_backends()]
    print("solvers:\n  " + "\n  ".join(solvers))
    return 0


def _run(args: argparse.Namespace) -> int:
    from .simulator import Simulation, make_solver

    scenario = spec.load(args.scenario)
    duration = args.duration or (scenario.quick_duration if args.quick else None)
    sim = Simulation(scenario, make_solver(args.solver))
    start = time.perf_counter()
    traj = sim.run(duration)
    wall = time.perf_counter() - start
    args.out.mkdir(parents=True, exist_ok=True)
    write_trajectory_csv(traj, args.out / "trajectory.csv")
    summary = summarize(scenario, args.solver, traj, wall)
    # comparisons run their baseline mission; a shortened horizon is not judged (docs/fidelity.md)
    summary["criteria"] = criteria.evaluate_all(scenario, traj, args.solver)
    summary["judged"] = criteria.judged(traj, scenario.duration, scenario.dt)
    summary["passed"] = all(c["passed"] for c in summary["criteria"])
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    if args.plots:
        from .plots import plot_run

        plot_run(traj, scenario, args.out, label=args.solver)
    status = ("PASS" if summary["passed"] else "FAIL") if summary["judged"] else "NOT JUDGED"
    print(f"{scenario.name} with {args.solver}: {status} ({wall:.1f} s wall)")
    for c in summary["criteria"]:
        mark = "ok " if c["passed"] else ("BAD" if summary["judged"] else " - ")
        t = c["reached_at"]
        reached = f", met from t = {t:.2f} s" if math.isfinite(t) else ""
        print(f"  [{mark}] {c['name']}: {c['value']:.4g} ({c['op']} {c['threshold']:g}){reached}")
    if not summary["judged"]:
        print("  (shortened horizon: the criteria speak of the whole mission; verdict not judged)")
    return 0 if summary["passed"] or not summary["judged"] else 1
