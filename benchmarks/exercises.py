"""The per-exercise part of ``report.md``: the verdict bullets, the full table, the figure."""

from __future__ import annotations

from . import metrics, optimality
from .format import fmt, rel, table
from .stats import best_cascade
from .verdict import verdict

METRIC_ROWS = [
    ("success", "success (all criteria)", "g"),
    ("criteria_passed", "criteria passed", "g"),
    ("time_to_complete_s", "mission complete at (s)", "s"),
    ("min_clearance", "min true clearance (m)", "g"),
    ("clearance_margin", "clearance margin over h_min (m)", "g"),
    ("joint_margin", "joint-limit margin (rad)", "g"),
    ("max_tilt", "max tilt (rad)", "g"),
    ("jump_max", "max ‖Δẏ‖∞ per step, overall", "g"),
    ("jump_max_at_s", "… at t (s)", "s"),
    ("jump_transition_max", "max ‖Δẏ‖∞ across transitions", "g"),
    ("jump_steady_max", "max ‖Δẏ‖∞ outside transitions", "g"),
    ("peak_linear", "peak ‖v‖ (m/s)", "g"),
    ("peak_angular", "peak ‖ω‖ (rad/s)", "g"),
    ("peak_joint", "peak |q̇ᵢ| (rad/s)", "g"),
    ("opt_lex_optimal_pct", "lex-optimal sampled steps (not worse)", "pct"),
    ("opt_exact_pct", "… of which no meaningful gap at all", "pct"),
    ("opt_traded", "steps trading a sub-tolerance loss for a gain below", "g"),
    ("opt_first_level", "first non-optimal level (most often)", "g"),
    ("opt_first_gap_mean", "gap at that level, mean", "e"),
    ("opt_first_gap_max", "gap at that level, max", "e"),
    ("opt_ref_fallback", "steps judged against the fallback reference", "g"),
    ("opt_ref_worse", "steps beating every reference (should be 0)", "g"),
    ("step_median_us", "step time median (µs)", "us"),
    ("step_p95_us", "step time p95 (µs)", "us"),
    ("step_max_us", "step time max (µs)", "us"),
    ("solve_median_us", "solve time median (µs)", "us"),
    ("solve_p95_us", "solve time p95 (µs)", "us"),
    ("solve_max_us", "solve time max (µs)", "us"),
    ("warmup_first_solve_s", "warm-up: first solve (s, JIT or cache load)", "g"),
    ("daqp_solve_median_us", "solve on sampled stacks, median (µs)", "us"),
    ("daqp_median_us", "DAQP hierarchical on the same stacks, median (µs)", "us"),
    ("daqp_ratio", "solve ÷ DAQP hierarchical, same stacks", "g"),
    ("qp_calls_mean", "backend QPs per step (mean)", "g"),
    ("fallbacks", "levels answered by a solver fallback", "g"),
]


def exercise_table(sc, rows: list[dict]) -> str:
    """Every metric of every solver on one exercise, one column per solver."""
    header = ["metric"] + [f"`{r['solver']}`" for r in rows]
    body = []
    for c in sc.criteria:
        key = metrics.slug(c.name)
        op = "<" if c.op == "below" else ">"
        body.append(
            [f"criterion: {c.name} ({op} {c.threshold:g})"]
            + [
                f"{fmt(r.get(f'crit_{key}'))} {fmt(r.get(f'pass_{key}'))}"
                if f"crit_{key}" in r
                else "–"
                for r in rows
            ]
        )
    for a in sc.actions:
        key = f"t_done_{metrics.slug(a.name)}"
        body.append([f"action '{a.name}' done at (s)"] + [fmt(r.get(key), "s") for r in rows])
    for key, label, kind in METRIC_ROWS:
        if not any(key in r for r in rows):
            continue
        values = [r.get(key) for r in rows]
        if key == "opt_first_level":
            values = [f"L{v}" if v not in ("", None) and v != "norm" else v for v in values]
            values = [v if v not in ("", None) else "none" for v in values]
        body.append([label] + [fmt(v, kind) for v in values])
    for name in sc.tasks:
        key = f"final_value_{name}"
        if any(key in r for r in rows):
            body.append([f"final value: {name}"] + [fmt(r.get(key)) for r in rows])
    gap_keys = sorted(
        {k for r in rows for k in r if k.startswith("gap_") and k.endswith("_max")},
        key=lambda k: (k == "gap_norm_max", k),
    )
    for key in gap_keys:
        level = key[len("gap_") : -len("_max")]
        label = "min ‖ẏ‖²" if level == "norm" else optimality.level_label(sc, int(level[1:]))
        body.append(
            [f"gap {label}: mean / max"]
            + [f"{fmt(r.get(f'gap_{level}_mean'), 'e')} / {fmt(r.get(key), 'e')}" for r in rows]
        )
    if any(r.get("error") for r in rows):
        body.append(["failed at t (s)"] + [fmt(r.get("failed_at_s"), "s") for r in rows])
        body.append(["error"] + [fmt(r.get("error") or "") for r in rows])
    return table(header, body, "l" + "r" * len(rows))


def exercises_section(result) -> str:
    """One subsection per exercise: verdict, table, figure."""
    parts = []
    for sc in result.scenarios:
        rows = [r.row for r in result.records if r.scenario == sc.name]
        icat = next((r for r in rows if r["solver"] == "icat"), None)
        best = best_cascade(result.records, sc.name)
        cas = next((r for r in rows if r["solver"] == best), None)
        if cas is None:  # every cascade backend failed: show the first failure
            cas = next((r for r in rows if r["method"] == "cascade"), None)
        horizon = rows[0].get("horizon_s", sc.duration) if rows else sc.duration
        parts.append(f"### {sc.name} — {sc.title or sc.name}\n")
        parts.append(
            f"Horizon {horizon:g} s ({'quick' if result.quick else 'full'}), "
            f"{len(sc.actions)} action(s), transition time {sc.transition_time:g} s. "
            f"Compared: iCAT vs the best cascade backend here (passing first, then fastest).\n"
        )
        parts += [f"- {line}" for line in verdict(sc, icat, cas, rows)]
        parts.append("")
        parts.append(exercise_table(sc, rows))
        parts.append("")
        fig = result.comparison_figures.get(sc.name)
        if fig:
            parts.append(f"![{sc.name}: iCAT vs cascade]({rel(fig, result.out)})\n")
    return "\n".join(parts) + "\n"
