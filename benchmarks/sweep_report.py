"""The outputs of a sweep, rebuilt from its stored rows at any time (``hqp sweep report DIR``).

* ``results.csv``: one tidy row per sample × solver — the sample's drawn values (``p_*``),
  success, every criterion (``crit_*`` value, ``pass_*`` verdict), margins, time to goal;
* ``success.csv``: per solver, runs, successes and the **Wilson score interval** of the success
  rate at 95 %: for ``k`` successes in ``n`` runs, ``p̂ = k/n`` and ``z = Φ⁻¹(0.975)``,
  ``(p̂ + z²/2n ± z·√(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n)`` (scipy's ``binomtest``); unlike the
  normal approximation it stays inside [0, 1] and keeps its coverage at 0 or n successes;
* ``figures/``: the empirical distribution (ECDF) per solver of the clearance margin, the
  joint-limit margin and the time to goal;
* ``report.md``: all of it, plus the paired comparison of the solvers on the same samples.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import sweep_store
from .results import result_columns, write_csv
from .solvers import BenchError
from .sweep_columns import CONFIDENCE, DISTRIBUTIONS, values


def wilson_interval(successes: int, runs: int, confidence: float = CONFIDENCE):
    """The Wilson score interval of a binomial proportion (NaN, NaN for no runs)."""
    if runs == 0:
        return math.nan, math.nan
    from scipy.stats import binomtest

    ci = binomtest(successes, runs).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def load(out) -> tuple[dict, list[dict]]:
    """The campaign's manifest and its rows (samples < N), sorted by sample then solver."""
    manifest = sweep_store.read_manifest(out)
    if manifest is None:
        raise BenchError(f"{out}: holds no sweep ({sweep_store.MANIFEST} missing)")
    order = {s: k for k, s in enumerate(manifest["solvers"])}
    rows = [
        r
        for r in sweep_store.read_rows(out)
        if r["sample"] < manifest["samples"] and r["solver"] in order
    ]
    rows.sort(key=lambda r: (r["sample"], order[r["solver"]]))
    return manifest, rows


def success_table(manifest: dict, rows: list[dict]) -> list[dict]:
    out = []
    for name in manifest["solvers"]:
        mine = [r for r in rows if r["solver"] == name]
        k = sum(bool(r.get("success")) for r in mine)
        lo, hi = wilson_interval(k, len(mine))
        entry = {
            "solver": name,
            "runs": len(mine),
            "successes": k,
            "errors": sum(bool(r.get("error")) for r in mine),
            "rate": k / len(mine) if mine else math.nan,
            "ci95_low": lo,
            "ci95_high": hi,
        }
        for key in sorted({k for r in mine for k in r if k.startswith("pass_")}):
            entry[f"rate_{key}"] = float(np.mean([bool(r.get(key)) for r in mine]))
        out.append(entry)
    return out


def figures(out: Path, manifest: dict, rows: list[dict]) -> dict[str, Path]:
    """One ECDF figure per distribution (NaN runs — e.g. goal never reached — keep the curve
    below 1: the height at the right end is the fraction of runs with a value)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths: dict[str, Path] = {}
    (out / "figures").mkdir(exist_ok=True)
    for column, label, stem in DISTRIBUTIONS:
        if stem in {p.stem for p in paths.values()}:
            continue  # the clearance margin was drawn: the min clearance is its fallback only
        if not any(np.isfinite(values(rows, s, column)).any() for s in manifest["solvers"]):
            continue
        fig, ax = plt.subplots(figsize=(6.4, 3.6))
        for name in manifest["solvers"]:
            v = values(rows, name, column)
            finite = np.sort(v[np.isfinite(v)])
            if v.size and finite.size:
                y = np.arange(1, finite.size + 1) / v.size
                ax.step(np.r_[finite[0], finite], np.r_[0.0, y], where="post", label=name)
        if column != "time_to_complete_s":
            ax.axvline(0.0, color="k", lw=0.8, ls=":")
        ax.set_xlabel(label)
        ax.set_ylabel("fraction of runs ≤ x")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        n_samples = len({r["sample"] for r in rows})  # fewer than N while incomplete
        ax.set_title(f"{manifest['scenario']}: {label}, {n_samples} samples", fontsize=10)
        fig.tight_layout()
        path = out / "figures" / f"{stem}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths[column] = path
    return paths


def render_sweep(out, plots: bool = True) -> list[dict]:
    """Write results.csv, success.csv, the figures and report.md; return the success table."""
    from .sweep_markdown import markdown

    out = Path(out)
    manifest, rows = load(out)
    lead = ["sample", "solver", "error", "success", "criteria_passed"]
    params = sorted({k for r in rows for k in r if k.startswith("p_")})
    rest = [c for c in result_columns(rows) if c not in lead and c not in params]
    write_csv(out / "results.csv", rows, lead + params + rest)
    table = success_table(manifest, rows)
    write_csv(out / "success.csv", table, list(dict.fromkeys(k for t in table for k in t)))
    figs = figures(out, manifest, rows) if plots and rows else {}
    (out / "report.md").write_text(markdown(out, manifest, rows, table, figs))
    return table
