"""``hqp bench``: every scenario × solver, a tidy results.csv and a Markdown report."""

from __future__ import annotations

import argparse
import sys

from hqp.scenarios.cli import output_folder, positive_int, positive_seconds


def add_parser(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="benchmark every scenario × solver (results.csv, report.md, figures)",
        description=(
            "Run every scenario with every solver (icat, cascade:<backend>) and write "
            "DIR/results.csv (one row per scenario × solver), DIR/optimality.csv, "
            "DIR/summary.json, DIR/report.md and DIR/figures/."
        ),
    )
    p.add_argument(
        "--scenarios",
        nargs="+",
        metavar="NAME",
        help="scenario names or YAML paths (default: every shipped scenario)",
    )
    p.add_argument(
        "--solvers",
        nargs="+",
        metavar="SOLVER",
        help="icat and/or cascade:BACKEND (default: icat + cascade on every installed "
        "backend among osqp, proxqp, daqp, quadprog, + other backends passing a probe)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="shortened horizons (each scenario's quick_duration), optimality every 10th step",
    )
    p.add_argument("--out", type=output_folder, required=True, metavar="DIR", help="output folder")
    p.add_argument(
        "--opt-every",
        type=positive_int,
        metavar="K",
        help="optimality re-solve at every K-th step (default: 10 with --quick, else 1)",
    )
    p.add_argument(
        "--duration",
        type=positive_seconds,
        metavar="SECONDS",
        help="override every scenario's horizon",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar (nor, when stderr is not a terminal, the per-run lines)",
    )
    p.set_defaults(func=_bench)


def _bench(args: argparse.Namespace) -> int:
    from .report import aggregate
    from .runner import run_bench

    result = run_bench(
        args.out,
        scenarios=args.scenarios,
        solver_names=args.solvers,
        quick=args.quick,
        opt_every=args.opt_every,
        duration=args.duration,
        plots=not args.no_plots,
        progress=not args.no_progress and sys.stderr.isatty(),
        log=not args.no_progress and not sys.stderr.isatty(),
    )
    agg, _ = aggregate(result)
    print(
        f"hqp bench: {len(result.scenarios)} scenario(s) × {len(result.solvers)} solver(s) "
        f"in {result.wall_s:.0f} s → {result.out / 'report.md'}"
    )
    if args.quick:
        print("  (quick: shortened horizons, so the success criteria of the full missions are")
        print("   not a verdict here; run `hqp bench` without --quick for them)")
    for a in agg:
        verdict = "" if args.quick else f"passed {a['passed']}/{a['runs']}  "
        print(
            f"  {a['solver']:<24} {verdict}step SGM {a['sgm_step_us']:.0f} µs "
            f"(×{a['sgm_step_rel']:.2f})  lex-optimal steps {a['lex_optimal_pct']:.1f} %"
        )
    return 0
