"""``hqp list``, ``hqp run`` and ``hqp replay``: the scenarios as runnable missions.

Every argument is checked before any simulation starts: a mistake ends in one line
``hqp: error: ...`` (exit status 2), never in a traceback nor after a long run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import hqp

from . import spec
from .report import FORMATS, summarize, trajectory_path, write_trajectory

#: A run longer than this (wall seconds) shows a progress bar on a terminal.
PROGRESS_DELAY_S = 2.0


# ---- argument types (argparse turns ArgumentTypeError into a one-line usage error) ----------


def positive_seconds(text: str) -> float:
    """An argparse type: a positive, finite number of seconds."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text}")
    return value


def positive_int(text: str) -> int:
    """An argparse type: an integer ≥ 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def folder_problem(path: Path) -> str | None:
    """Why ``path`` cannot be used as an output folder (None if it exists or can be created)."""
    if path.exists() and not path.is_dir():
        return f"{path} exists and is not a folder"
    ancestor = path.absolute()
    while not ancestor.exists():  # nearest existing ancestor: must be a writable folder
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        return f"cannot create {path}: {ancestor} is a file"
    if not os.access(ancestor, os.W_OK | os.X_OK):
        return f"cannot write in {ancestor}"
    return None


def output_folder(text: str) -> Path:
    """An argparse type: a folder that exists or can be created (checked, not created)."""
    problem = folder_problem(Path(text))
    if problem:
        raise argparse.ArgumentTypeError(problem)
    return Path(text)


def make_output_folder(path: Path) -> Path:
    """Create ``path`` (and its parents); an OS failure becomes an :class:`hqp.HqpError`."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise hqp.ConfigurationError(f"cannot create the output folder {path}: {exc}") from None
    return path


def solver_name(text: str) -> str:
    """An argparse type: ``icat``, ``cascade[:BACKEND]`` or ``cascade-exact[:BACKEND]`` with an
    installed backend (read by :func:`hqp.scenarios.solvers.parse`, the one parser of names)."""
    from .solvers import parse

    try:
        parse(text)
    except hqp.HqpError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


# ---- sub-commands --------------------------------------------------------------------------


def add_parser(sub) -> None:
    p = sub.add_parser("list", help="list the scenarios and the solvers")
    p.set_defaults(func=_list)
    _add_run(sub)
    _add_replay(sub)


def _add_run(sub) -> None:
    p = sub.add_parser(
        "run",
        help="run one scenario with one solver",
        description="Run one mission and write OUT/trajectory.csv and OUT/summary.json "
        "(docs/running.md).",
    )
    p.add_argument("scenario", help="scenario name (see `hqp list`) or path to a YAML file")
    p.add_argument(
        "--solver",
        default="cascade",
        type=solver_name,
        help="icat | cascade[:BACKEND] (damped, default backend quadprog) | "
        "cascade-exact[:BACKEND] (no damping); default: cascade",
    )
    p.add_argument("--out", type=output_folder, required=True, help="output folder")
    p.add_argument("--plots", action="store_true", help="also write PNG figures")
    p.add_argument(
        "--duration", type=positive_seconds, help="override the scenario's duration (s, > 0)"
    )
    p.add_argument("--quick", action="store_true", help="run the scenario's shortened horizon")
    fmt_help = "trajectory: csv (with its schema) or parquet (compact, for long runs)"
    p.add_argument("--format", choices=FORMATS, default="csv", help=fmt_help)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_run)


def _add_replay(sub) -> None:
    p = sub.add_parser(
        "replay",
        help="write a 3-D replay (self-contained HTML) of one run or two side by side",
        description="Write a self-contained HTML page playing the run(s) in 3-D at real time "
        "with a time slider (docs/replay.md). Open it in any browser; no server needed.",
    )
    p.add_argument("run_dirs", nargs="+", metavar="RUN_DIR", help="1 or 2 `hqp run` folders")
    p.add_argument("--out", type=Path, help="HTML file (default: RUN_DIR/replay.html)")
    p.add_argument(
        "--stride",
        type=positive_int,
        default=1,
        help="keep every N-th control step as an animation frame (default 1: every step)",
    )
    p.add_argument(
        "--scenario", help="scenario name or file, when the run's summary.json cannot find it"
    )
    p.set_defaults(func=_replay)


def _list(args: argparse.Namespace) -> int:
    print("scenarios:")
    for name in spec.scenario_names():
        sc = spec.load(name)
        print(f"  {name:<22} {sc.title}")
    backends = hqp.available_backends()
    solvers = (
        ["icat"] + [f"cascade:{b}" for b in backends] + [f"cascade-exact:{b}" for b in backends]
    )
    print("solvers (cascade alone = cascade:quadprog):\n  " + "\n  ".join(solvers))
    return 0


def _run(args: argparse.Namespace) -> int:
    from .simulator import Simulation, make_solver

    scenario = spec.load(args.scenario)
    duration = args.duration or (scenario.quick_duration if args.quick else None)
    sim = Simulation(scenario, make_solver(args.solver))
    make_output_folder(args.out)  # before the simulation: a bad --out costs nothing
    n_steps = int(round((duration or scenario.duration) / scenario.dt))
    start = time.perf_counter()
    with _progress_bar(n_steps, scenario.name, enabled=not args.no_progress) as bar:
        traj = sim.run(duration, progress=bar.update if bar is not None else None)
    wall = time.perf_counter() - start
    write_trajectory(traj, trajectory_path(args.out, args.format))
    summary = summarize(scenario, args.solver, traj, wall)  # judged as docs/fidelity.md says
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
    if summary["stopped"]:
        print(f"  [BAD] the simulator ended the run: {summary['stopped']}")
    if not summary["judged"]:
        print("  (shortened horizon: the criteria speak of the whole mission; verdict not judged)")
    return 0 if summary["passed"] or not summary["judged"] else 1


class _NoBar:
    """Stands in for a tqdm bar when none is shown."""

    def __enter__(self):
        return None

    def __exit__(self, *exc) -> None:
        return None


def _progress_bar(total: int, name: str, enabled: bool):
    """A tqdm bar over the control steps (with ETA) on a terminal; it appears only once the run
    has lasted :data:`PROGRESS_DELAY_S`, so short runs print nothing extra."""
    if not (enabled and sys.stderr.isatty()):
        return _NoBar()
    from tqdm import tqdm

    return tqdm(
        total=total, desc=name, unit="step", delay=PROGRESS_DELAY_S, leave=False, miniters=50
    )


def _replay(args: argparse.Namespace) -> int:
    from .replay import write_replay

    if len(args.run_dirs) > 2:
        raise hqp.ConfigurationError(
            f"hqp replay takes one or two run folders, got {len(args.run_dirs)}"
        )
    out = args.out or Path(args.run_dirs[0]) / "replay.html"
    if out.is_dir():
        raise hqp.ConfigurationError(f"--out {out} is a folder; give an .html file name")
    problem = folder_problem(out.parent)
    if problem:
        raise hqp.ConfigurationError(f"--out: {problem}")
    page = write_replay(
        [Path(d) for d in args.run_dirs], out, stride=args.stride, scenario=args.scenario
    )
    print(f"replay of {page.frames} frame(s) at {page.fps:g} fps → {out} ({page.size_mb:.1f} MB)")
    return 0
