"""``report.md`` from a benchmark's stored results: figures, then the Markdown page.

:func:`render_report` reads a benchmark folder (:func:`benchmarks.results.load`) and writes its
``report.md`` and summary figures; :func:`write` does the same for a result still in memory. The
runner writes the results first and renders from them, so a report can always be rebuilt.
"""

from __future__ import annotations

import sys
from pathlib import Path

from . import figures, render, results
from .format import fmt, table  # noqa: F401 (re-exported for other report writers)
from .stats import aggregate  # noqa: F401 (the CLI prints the aggregate)


def write(result: results.BenchResult, plots: bool = True) -> Path:
    """Write ``report.md`` (and, with ``plots``, its summary figures) for ``result``."""
    made = {}
    if plots:
        for key, fn in (
            ("step_time", figures.step_time_figure),
            ("by_exercise", figures.step_time_by_exercise_figure),
        ):
            try:
                made[key] = fn(result)
            except Exception as exc:  # a figure must never cost the report
                print(f"hqp bench: figure {key} failed: {exc}", file=sys.stderr)
    path = result.out / "report.md"
    path.write_text(render.render(result, made))
    return path


def render_report(out_dir, plots: bool = True) -> Path:
    """Rebuild ``out_dir/report.md`` from the stored results in ``out_dir``; return its path."""
    result = results.load(out_dir)
    (result.out / "figures").mkdir(parents=True, exist_ok=True)
    return write(result, plots=plots)
