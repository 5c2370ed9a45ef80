"""``hqp bench`` (every scenario × solver, a tidy results.csv and a Markdown report),
``hqp bench report DIR`` (rebuild it from the stored runs) and ``hqp sweep`` (Monte-Carlo
campaigns, :mod:`benchmarks.sweep`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hqp.scenarios.cli import output_folder, positive_int, positive_seconds


def _error(message: str):
    from .solvers import BenchError  # heavy imports only when a command runs

    return BenchError(message)


def _stop_on_sigterm() -> None:
    """SIGTERM (a batch system's time limit, ``kill``) stops like Ctrl-C: the stored runs stay
    and the message says how to resume. (A job started in the background of a non-interactive
    shell ignores SIGINT, so SIGTERM is how such a campaign is stopped.)"""
    import signal

    def stop(signum, frame):
        raise KeyboardInterrupt

    try:
        signal.signal(signal.SIGTERM, stop)
    except ValueError:  # not the main thread (an embedding application): leave it alone
        pass


def add_parser(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="benchmark every scenario × solver (results.csv, report.md, figures)",
        description=(
            "Run every scenario with every solver (icat, cascade:<backend>) and write "
            "DIR/results.csv (one row per scenario × solver), DIR/optimality.csv, "
            "DIR/summary.json, DIR/report.md and DIR/figures/. Each finished run is stored in "
            "DIR/runs/ at once: --resume continues an interrupted benchmark, and "
            "`hqp bench report DIR` rebuilds the tables, figures and report from the stored runs "
            "without running anything."
        ),
        usage="hqp bench [options] --out DIR | hqp bench report DIR",
    )
    p.add_argument(
        "report",
        nargs="*",
        metavar="report DIR",
        help="rebuild DIR's results.csv, report.md and figures from its stored runs "
        "(a benchmark's or a sweep's), running nothing",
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
    p.add_argument("--out", type=output_folder, metavar="DIR", help="output folder (required)")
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
    add_scale_options(p, "runs")
    p.set_defaults(func=_bench)


def add_scale_options(p: argparse.ArgumentParser, what: str) -> None:
    """--jobs, --scheduler, --resume: where the independent runs execute (docs/scale.md)."""
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        metavar="N",
        help=f"run the {what} in N local worker processes (BLAS threads 1 each; default 1)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help=f"run the {what} on the Dask distributed scheduler at ADDRESS (e.g. tcp://host:8786)"
        "; its workers need hqp installed",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help=f"keep the {what} already stored in --out by the same command and run the rest",
    )


def _bench(args: argparse.Namespace) -> int:
    if args.report:
        return _report(args)
    if args.out is None:
        raise _error("hqp bench: --out DIR is required (or: hqp bench report DIR)")
    _stop_on_sigterm()
    try:
        return _run(args)
    except KeyboardInterrupt:
        print(
            f"\nhqp bench: interrupted; the finished runs are stored in {args.out}/runs: "
            "continue with the same command plus --resume",
            file=sys.stderr,
        )
        return 130


def _report(args: argparse.Namespace) -> int:
    if len(args.report) != 2 or args.report[0] != "report":
        raise _error(
            f"hqp bench: unexpected argument(s) {' '.join(args.report)!r}; "
            "use `hqp bench [options] --out DIR` or `hqp bench report DIR`"
        )
    out = Path(args.report[1])
    from .sweep_store import is_sweep

    if is_sweep(out):
        from .sweep_report import render_sweep

        render_sweep(out, plots=not args.no_plots)
        path = out / "report.md"
    else:
        from .rebuild import render_report

        path = render_report(out, plots=not args.no_plots)
    print(f"hqp bench report: rebuilt {path} from the stored runs")
    return 0


def _run(args: argparse.Namespace) -> int:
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
        jobs=args.jobs,
        scheduler=args.scheduler,
        resume=args.resume,
    )
    agg, _ = aggregate(result)
    print(
        f"hqp bench: {len(result.scenarios)} scenario(s) × {len(result.solvers)} solver(s) "
        f"in {result.wall_s:.0f} s ({result.executor}"
        + (f"; {result.resumed} run(s) resumed from the store" if result.resumed else "")
        + f") → {result.out / 'report.md'}"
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
    from .speed_table import ratio_summary

    print("  " + ratio_summary(result.rows))
    return 0


def add_sweep_parser(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="Monte-Carlo campaign of one scenario (success rates with Wilson intervals)",
        description=(
            "Run N samples of SCENARIO (start pose, task gains, disturbance, altitude-sensor "
            "noise and seafloor offset drawn from a seed; the scenario's `sweep:` section or "
            "--vary say what varies) with every solver, and write DIR/results.csv (one row per "
            "sample × solver), DIR/success.csv (success rate per solver, 95 %% Wilson "
            "interval), DIR/figures/ and DIR/report.md. Each finished run is stored in "
            "DIR/rows.jsonl at once: --resume continues an interrupted campaign; "
            "`hqp sweep report DIR` rebuilds the outputs from it. See docs/scale.md."
        ),
        usage="hqp sweep SCENARIO [options] --out DIR | hqp sweep report DIR",
    )
    p.add_argument("target", nargs="+", metavar="SCENARIO", help="scenario name or YAML path")
    p.add_argument("--out", type=output_folder, metavar="DIR", help="output folder (required)")
    p.add_argument(
        "--samples",
        "-n",
        type=int,
        metavar="N",
        help="samples (default: the scenario's sweep.samples, else 100)",
    )
    p.add_argument(
        "--seed", type=int, metavar="S", help="random seed (default: sweep.seed, else 0)"
    )
    p.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="set one variation, e.g. start.position=0.5, gains=0.2, "
        "disturbance.amplitude=[0,0.1], altitude_noise=0.02, seafloor_offset=0.3 (repeatable)",
    )
    p.add_argument(
        "--solvers", nargs="+", metavar="SOLVER", help="solvers (default: icat cascade:quadprog)"
    )
    p.add_argument("--quick", action="store_true", help="each scenario's quick_duration horizon")
    p.add_argument("--duration", type=float, metavar="SECONDS", help="override the horizon")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar nor run lines")
    add_scale_options(p, "runs")
    p.set_defaults(func=_sweep)


def _sweep(args: argparse.Namespace) -> int:
    if args.target[0] == "report" and len(args.target) == 2:
        from .sweep_report import render_sweep

        render_sweep(Path(args.target[1]), plots=not args.no_plots)
        print(f"hqp sweep report: rebuilt {Path(args.target[1]) / 'report.md'}")
        return 0
    if len(args.target) != 1:
        raise _error(f"hqp sweep: expected one SCENARIO (or `report DIR`), got {args.target}")
    if args.out is None:
        raise _error("hqp sweep: --out DIR is required")
    from .sweep import run_sweep

    _stop_on_sigterm()
    try:
        summary = run_sweep(
            args.target[0],
            args.out,
            samples=args.samples,
            seed=args.seed,
            vary=args.vary,
            solver_names=args.solvers,
            quick=args.quick,
            duration=args.duration,
            jobs=args.jobs,
            scheduler=args.scheduler,
            resume=args.resume,
            progress=not args.no_progress and sys.stderr.isatty(),
            log=not args.no_progress and not sys.stderr.isatty(),
            plots=not args.no_plots,
        )
    except KeyboardInterrupt:
        print(
            f"\nhqp sweep: interrupted; the finished runs are stored in {args.out}: continue "
            "with the same command plus --resume",
            file=sys.stderr,
        )
        return 130
    print(f"hqp sweep: {args.target[0]} → {args.out / 'report.md'}")
    for t in summary:
        print(
            f"  {t['solver']:<24} success {t['successes']}/{t['runs']} "
            f"({100 * t['rate']:.1f} %, 95 % Wilson [{100 * t['ci95_low']:.1f}, "
            f"{100 * t['ci95_high']:.1f}] %)"
        )
    return 0
