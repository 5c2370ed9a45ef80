"""``hqp bench report DIR``: rebuild results.csv, report.md and the figures of a finished
benchmark from what it stored (``DIR/runs/``, ``DIR/summary.json``), running nothing.

This is the one place where stored results meet the report code (:func:`runner.write_outputs`
and :mod:`benchmarks.report`): the per-pair rows, per-level optimality rows and per-step times
come from :mod:`benchmarks.store`, the measurements made once per benchmark (the per-level time
breakdown, DAQP's yardstick, machine and load) from ``summary.json``.
"""

from __future__ import annotations

import json
from pathlib import Path

from hqp.scenarios import spec

from . import store
from .solvers import BenchError


def load_result(out):
    """The :class:`runner.BenchResult` of the finished benchmark stored in ``out``."""
    from .runner import BenchResult

    out = Path(out)
    if not out.is_dir():
        raise BenchError(f"{out}: no such folder")
    manifest = store.read_manifest(out)
    if manifest is None or manifest.get("kind") != "bench":
        raise BenchError(f"{out}: holds no stored benchmark ({store.root(out)}/{store.MANIFEST})")
    try:
        summary = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        raise BenchError(
            f"{out}: the benchmark did not finish (no readable summary.json); complete it with "
            "the same `hqp bench` command plus --resume"
        ) from None
    scenarios = [_scenario(name, path) for name, path in manifest["scenarios"].items()]
    records, missing = [], []
    for sc in scenarios:
        for solver in manifest["solvers"]:
            outcome = store.load(out, sc.name, solver, trajectory=False)
            if outcome is None:
                missing.append(f"{sc.name} · {solver}")
            else:
                records.append(outcome.record)
    if missing:
        raise BenchError(
            f"{out}: {len(missing)} run(s) not stored ({', '.join(missing[:5])}…); "
            "complete it with the same `hqp bench` command plus --resume"
        )
    return BenchResult(
        out=out,
        command=summary["command"],
        quick=summary["mode"] == "quick",
        scenarios=scenarios,
        solvers=list(manifest["solvers"]),
        skipped_backends=summary.get("skipped_backends", {}),
        skipped_scenarios=summary.get("skipped_scenarios", {}),
        records=records,
        machine_start=summary["machine"],
        load_end=summary.get("load_average_end", ""),
        opt_every=summary["opt_every"],
        largest=summary.get("largest", {}),
        breakdown=_keys_back(summary.get("breakdown", {})),
        daqp=summary.get("daqp_hierarchical", {}),
        agreement=summary.get("reference_agreement", {}),
        wall_s=summary["wall_s"],
        executor=summary.get("executor", ""),
    )


def _keys_back(breakdown: dict) -> dict:
    """JSON made the level keys of ``level_us`` strings: give them back their listed form."""
    by_text = {str(k): k for k in breakdown.get("levels", [])}
    for m in breakdown.get("methods", {}).values():
        if isinstance(m.get("level_us"), dict):
            m["level_us"] = {by_text.get(k, k): v for k, v in m["level_us"].items()}
    return breakdown


def _scenario(name: str, path: str):
    """The scenario as stored: the same file when it still exists, else the shipped one."""
    try:
        return spec.load(path if Path(path).exists() else name)
    except spec.ScenarioError as exc:
        raise BenchError(f"stored scenario {name} ({path}) no longer loads: {exc}") from None


def render_report(out, plots: bool = True) -> Path:
    """Rebuild ``out``'s tables, figures and report.md; returns the report's path."""
    from .execution import comparison_figure
    from .runner import write_outputs

    result = load_result(out)
    if plots:
        (result.out / "figures").mkdir(exist_ok=True)
        for sc in result.scenarios:
            path, _ = comparison_figure(result.out, sc, result.records, plots)
            if path is not None:
                result.comparison_figures[sc.name] = path
    write_outputs(result, plots=plots)
    return result.out / "report.md"
