"""report.md of a sweep: success with Wilson intervals, criteria, paired comparison, margins."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .format import fmt, table
from .sweep_columns import CONFIDENCE, DISTRIBUTIONS, values

#: Quantiles of the distribution tables.
QUANTILES = (0.05, 0.5, 0.95)


def _pct(x: float) -> str:
    return "—" if not math.isfinite(x) else f"{100 * x:.1f} %"


def _success(tab: list[dict]) -> str:
    rows = [
        [
            f"`{t['solver']}`",
            str(t["runs"]),
            str(t["successes"]),
            _pct(t["rate"]),
            f"[{_pct(t['ci95_low'])}, {_pct(t['ci95_high'])}]",
            str(t["errors"]),
        ]
        for t in tab
    ]
    head = [
        "solver",
        "runs",
        "successes",
        "success rate",
        f"{CONFIDENCE:.0%} Wilson interval",
        "solver errors",
    ]
    return table(head, rows, "lrrrrr")


def _criteria(tab: list[dict]) -> str:
    keys = sorted({k for t in tab for k in t if k.startswith("rate_pass_")})
    if not keys:
        return ""
    rows = [
        [k[len("rate_pass_") :].replace("_", " ")] + [_pct(t.get(k, math.nan)) for t in tab]
        for k in keys
    ]
    return table(["criterion passed in"] + [f"`{t['solver']}`" for t in tab], rows)


def _paired(manifest: dict, rows: list[dict]) -> str:
    """Each solver against the first on the same samples (exact McNemar test on discordant)."""
    from scipy.stats import binomtest

    solvers = manifest["solvers"]
    by = {(r["sample"], r["solver"]): bool(r.get("success")) for r in rows}
    out = []
    for b in solvers[1:]:
        a = solvers[0]
        both = [s for s in range(manifest["samples"]) if (s, a) in by and (s, b) in by]
        only_a = sum(by[(s, a)] and not by[(s, b)] for s in both)
        only_b = sum(by[(s, b)] and not by[(s, a)] for s in both)
        pp = sum(by[(s, a)] and by[(s, b)] for s in both)
        d = only_a + only_b
        p = binomtest(only_a, d, 0.5).pvalue if d else math.nan
        out.append(
            [
                f"`{a}` vs `{b}`",
                str(len(both)),
                str(pp),
                str(only_a),
                str(only_b),
                str(len(both) - pp - d),
                fmt(p),
            ]
        )
    if not out:
        return ""
    head = [
        "pair",
        "samples",
        "both pass",
        "only first",
        "only second",
        "both fail",
        "McNemar p (exact)",
    ]
    return table(head, out)


def _quantiles(manifest: dict, rows: list[dict]) -> str:
    columns = [(c, label) for c, label, _ in DISTRIBUTIONS] + [("max_tilt", "max tilt (rad)")]
    out = []
    for column, label in columns:
        for name in manifest["solvers"]:
            v = values(rows, name, column)
            f = v[np.isfinite(v)]
            if not f.size:
                continue
            q = np.quantile(f, QUANTILES)
            out.append(
                [
                    label,
                    f"`{name}`",
                    f"{f.size}/{v.size}",
                    fmt(float(np.min(f))),
                    *(fmt(float(x)) for x in q),
                    fmt(float(np.max(f))),
                ]
            )
    head = ["quantity", "solver", "runs with a value", "min", "p5", "median", "p95", "max"]
    return table(head, out, "llrrrrrr")


def _variations(manifest: dict) -> str:
    v = manifest["variations"]
    amp = v["amplitude"]
    rows = [
        ["start position", f"x, y, z offsets ~ U(±{v['position']}) m"],
        ["start yaw", f"offset ~ U(±{fmt(v['yaw'])}) rad"],
        ["start joints", f"each offset ~ U(±{fmt(v['q'])}) rad, clipped into the limits"],
        ["task gains", f"each gain × (1 + U(±{fmt(v['gains'])}))"],
        [
            "disturbance",
            f"amplitude ~ U({fmt(amp[0])}, {fmt(amp[1])}) m/s at "
            f"{fmt(v['frequency'])} Hz, direction {v['direction']}",
        ],
        ["altitude noise", f"Gaussian, σ = {fmt(v['altitude_noise'])} m per reading"],
        ["seafloor offset", f"~ U(±{fmt(v['seafloor_offset'])}) m"],
    ]
    return table(["what varies", "how"], rows, "ll")


def _sessions(manifest: dict, rows: list[dict]) -> str:
    lines = []
    for k, s in enumerate(manifest.get("sessions", []), 1):
        lines.append(
            f"- session {k} ({s.get('started', '?')}): {s.get('runs', 0)} runs in "
            f"{s.get('wall_s', math.nan) / 60:.1f} min on {s.get('executor', '?')}, "
            f"load average {s.get('load_start')} → {s.get('load_end')}"
        )
    cpu = sum(float(r.get("wall_s") or 0.0) for r in rows)
    lines.append(f"- simulated runs' own wall times add up to {cpu / 60:.1f} min")
    return "\n".join(lines)


def markdown(out: Path, manifest: dict, rows: list[dict], tab: list[dict], figs: dict) -> str:
    n, solvers = manifest["samples"], manifest["solvers"]
    expected = n * len(solvers)
    parts = [
        f"# Sweep of {manifest['scenario']}: {n} samples × {len(solvers)} solver(s)",
        "",
        f"Reproduce with: `{manifest['command']}`",
        "",
        f"Each sample draws the variations below from seed {manifest['seed']} (stream "
        "`SeedSequence(seed, spawn_key=(sample, quantity))`), and every solver runs the same "
        f"samples over a {manifest['horizon_s']:g} s horizon"
        f"{' (quick)' if manifest.get('quick') else ''}; a run succeeds when every criterion of "
        "the scenario file passes.",
        "",
    ]
    if len(rows) < expected:
        parts += [
            f"> **Incomplete**: {len(rows)} of {expected} runs stored; continue with the "
            "same command plus `--resume`.",
            "",
        ]
    parts += ["## Success", "", _success(tab), ""]
    for section, text in (
        ("Criteria", _criteria(tab)),
        ("Paired comparison", _paired(manifest, rows)),
    ):
        if text:
            parts += [f"## {section}", "", text, ""]
    parts += ["## Margins and time to goal", "", _quantiles(manifest, rows), ""]
    parts += [f"![{col}]({p.relative_to(out)})" for col, p in figs.items()]
    parts += [
        "",
        "The figures are empirical distribution functions: the height at x is the "
        "fraction of runs whose value is ≤ x; runs without a value (e.g. the goal never "
        "reached) keep the curve below 1.",
        "",
        "## What varies",
        "",
        _variations(manifest),
        "",
        "## Runs",
        "",
        _sessions(manifest, rows),
        "",
    ]
    return "\n".join(parts)
