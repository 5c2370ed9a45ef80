"""``report.md``: the comparison a reader wants first, then the details, then the machine.

Layout: aggregate table (success rate, shifted geometric mean of step time), speed targets on
the largest exercise hierarchy, where the time goes (per level, and DAQP's hierarchical mode as
a yardstick), one section per exercise (a verdict — which method did better, on what, by how
much — then the full table and the side-by-side figure), the definitions, and the machine and
version information with the exact command.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from hqp.scenarios.simulator import MISSION_DAMPING

from . import metrics, optimality
from .metrics import SGM_SHIFT_US, shifted_geometric_mean

#: Speed targets (µs, median step of the largest exercise hierarchy). Reported, never asserted.
TARGET_CASCADE_US = 300.0
TARGET_ICAT_US = 1000.0


# -- formatting ------------------------------------------------------------------------------------
def _isnum(v) -> bool:
    return isinstance(v, int | float | np.floating | np.integer) and not isinstance(v, bool)


def fmt(v, kind: str = "g") -> str:
    if v is None or v == "":
        return "–"
    if isinstance(v, bool | np.bool_):
        return "✓" if v else "✗"
    if not _isnum(v):
        return str(v)
    v = float(v)
    if math.isnan(v):
        return "–"
    if math.isinf(v):
        return "∞" if v > 0 else "−∞"
    if kind == "us":
        return f"{v:.0f}"
    if kind == "pct":
        return f"{v:.1f} %"
    if kind == "e":
        return "0" if v == 0 else f"{v:.1e}"
    if kind == "s":
        return f"{v:.2f}"
    return f"{v:.4g}"


def table(header: list[str], rows: list[list[str]], align: str | None = None) -> str:
    align = align or ("l" + "r" * (len(header) - 1))
    sep = ["---:" if a == "r" else ":---" for a in align]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(sep) + " |"]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _rel(path: Path, out: Path) -> str:
    try:
        return str(Path(path).relative_to(out))
    except ValueError:
        return str(path)


# -- aggregate ---------------------------------------------------------------------------------
def aggregate(result) -> tuple[list[dict], int]:
    """Per-solver aggregate rows and the number of exercises every solver ran without error."""
    by_solver = {s: [r.row for r in result.records if r.solver == s] for s in result.solvers}
    scen_ok = [
        sc.name
        for sc in result.scenarios
        if all(
            any(r["scenario"] == sc.name and not r["error"] for r in rows)
            for rows in by_solver.values()
        )
    ]
    out = []
    for s, rows in by_solver.items():
        ok = [r for r in rows if not r["error"]]
        common = [r for r in ok if r["scenario"] in scen_ok]
        pooled = [rec.step_time for rec in result.records if rec.solver == s]
        pooled = np.concatenate(pooled) if pooled else np.zeros(0)
        sampled = sum(r.get("opt_sampled", 0) or 0 for r in ok)
        optimal = sum(
            (r.get("opt_lex_optimal_pct", 0) or 0) * (r.get("opt_sampled", 0) or 0) / 100
            for r in ok
        )
        jumps = [r.get("jump_transition_max", math.nan) for r in ok]
        jumps = [j for j in jumps if _isnum(j) and not math.isnan(j)]
        out.append(
            {
                "solver": s,
                "runs": len(rows),
                "errors": len(rows) - len(ok),
                "passed": sum(bool(r.get("success")) for r in rows),
                "success_rate": 100.0 * sum(bool(r.get("success")) for r in rows) / len(rows)
                if rows
                else math.nan,
                "sgm_step_us": shifted_geometric_mean([r["step_median_us"] for r in common]),
                "sgm_solve_us": shifted_geometric_mean([r["solve_median_us"] for r in common]),
                "pooled_median_us": float(np.median(pooled) * 1e6) if pooled.size else math.nan,
                "pooled_p95_us": float(np.percentile(pooled, 95) * 1e6)
                if pooled.size
                else math.nan,
                "lex_optimal_pct": 100.0 * optimal / sampled if sampled else math.nan,
                "jump_transition_median": float(np.median(jumps)) if jumps else math.nan,
            }
        )
    best_step = min((a["sgm_step_us"] for a in out if not math.isnan(a["sgm_step_us"])), default=1)
    best_solve = min(
        (a["sgm_solve_us"] for a in out if not math.isnan(a["sgm_solve_us"])), default=1
    )
    for a in out:
        a["sgm_step_rel"] = (a["sgm_step_us"] + SGM_SHIFT_US) / (best_step + SGM_SHIFT_US)
        a["sgm_solve_rel"] = (a["sgm_solve_us"] + SGM_SHIFT_US) / (best_solve + SGM_SHIFT_US)
    return out, len(scen_ok)


def aggregate_table(result) -> str:
    agg, n_common = aggregate(result)
    rows = []
    for a in agg:
        rows.append(
            [
                f"`{a['solver']}`",
                f"{a['passed']}/{a['runs']}" + (f" ({a['errors']} errored)" if a["errors"] else ""),
                fmt(a["success_rate"], "pct"),
                f"{fmt(a['sgm_step_rel'], 'g')} ({fmt(a['sgm_step_us'], 'us')} µs)",
                f"{fmt(a['sgm_solve_rel'], 'g')} ({fmt(a['sgm_solve_us'], 'us')} µs)",
                f"{fmt(a['pooled_median_us'], 'us')} / {fmt(a['pooled_p95_us'], 'us')}",
                fmt(a["lex_optimal_pct"], "pct"),
                fmt(a["jump_transition_median"]),
            ]
        )
    header = [
        "solver",
        "passed",
        "success rate",
        "step time SGM (×best, µs)",
        "solve time SGM (×best, µs)",
        "all steps median / p95 (µs)",
        "lex-optimal steps",
        "transition jump (median)",
    ]
    note = (
        f"Shifted geometric mean (SGM) with shift **{SGM_SHIFT_US:g} µs** of each exercise's "
        f"median per-step time, over the {n_common} exercises every solver ran without error, "
        "as qpbenchmark aggregates run times: `SGM = exp(mean(log(t + s))) − s`; the ×best "
        "column is `(SGM + s)/(SGM_best + s)` (1 = fastest). *lex-optimal steps*: share of the "
        "sampled steps (outside transitions) where the solver is not meaningfully worse than "
        "the exact reference at the first level where they differ. "
        "*transition jump*: median over exercises of `max ‖ẏ(t+dt) − ẏ(t)‖∞` across transitions. "
        f"`cascade:<backend>` is the missions' cascade, with the damping μ = {MISSION_DAMPING:g} "
        "on equality levels that keeps joint rates bounded near singularities; it is *not* "
        "lexicographically optimal where that damping acts, by design. "
        "`cascade-exact:<backend>` is the undamped cascade: the gap between the two rows is "
        "what the damping costs in optimality and buys in smoothness."
    )
    return table(header, rows) + "\n\n" + note


# -- speed targets and time breakdown -----------------------------------------------------------
def speed_section(result) -> str:
    lg = result.largest
    if not lg or "scenario" not in lg:
        return "No run produced a hierarchy to time.\n"
    name = lg["scenario"]
    rows = {r.solver: r.row for r in result.records if r.scenario == name and not r.row["error"]}
    lines = [
        f"Largest exercise hierarchy: **{name}** ({lg['rows']} task rows in {lg['levels']} "
        f"levels at its largest step). Median over every step of its "
        f"{'quick-horizon ' if result.quick else ''}run:",
        "",
    ]
    cascades = {s: r for s, r in rows.items() if r["method"] == "cascade"}
    fastest = min(cascades, key=lambda s: cascades[s]["step_median_us"]) if cascades else None
    body = []
    for s, r in rows.items():
        if r["method"] == "icat":
            target, label = TARGET_ICAT_US, "≤ 1 ms (iCAT)"
        elif s == fastest:
            target, label = TARGET_CASCADE_US, "≤ 300 µs (cascade, fastest backend)"
        else:
            target, label = None, "–"
        step = r["step_median_us"]
        verdict = "–" if target is None else ("**met**" if step <= target else "**missed**")
        body.append(
            [
                f"`{s}`",
                fmt(step, "us"),
                fmt(r["kinematics_median_us"], "us"),
                fmt(r["task_median_us"], "us"),
                fmt(r["solve_median_us"], "us"),
                fmt(r["step_p95_us"], "us"),
                label,
                verdict,
            ]
        )
    header = ["solver", "step", "kinematics", "task assembly", "solve", "step p95", "target"]
    lines.append(table(header + ["verdict"], body))
    lines.append("")
    lines.append(
        "All times in µs. *step* = kinematics + task assembly + solve (the simulator's "
        "`step_time`; integration and logging excluded). The medians of the three parts need "
        "not add up to the median step. Targets are reported, never asserted by a test. "
        f"The machine is shared (load average {result.machine_start.get('load_average')} at "
        f"the start, {result.load_end} at the end): absolute times carry that noise."
    )
    return "\n".join(lines) + "\n"


def breakdown_section(result) -> str:
    b, d = result.breakdown, result.daqp
    if not b or not b.get("methods"):
        return "No stacks were sampled.\n"
    keys = b["levels"]
    header = ["method", "stack"] + [f"L{k}" for k in keys] + ["min-norm", "other", "solve()"]
    header += ["p95"]
    rows = []
    for name, m in b["methods"].items():
        rows.append(
            [f"`{name}`", fmt(m["stack_us"], "us")]
            + [fmt(m["level_us"].get(k, math.nan), "us") for k in keys]
            + [
                fmt(m["norm_us"], "us"),
                fmt(m["other_us"], "us"),
                f"**{fmt(m['total_us'], 'us')}**",
                fmt(m["total_p95_us"], "us"),
            ]
        )
    if d.get("available"):
        rows.append(
            ["DAQP hierarchical (yardstick)", "–"]
            + ["–"] * len(keys)
            + ["–", "–", f"**{fmt(d['wall_us'], 'us')}**", fmt(d["wall_p95_us"], "us")]
        )
    sc = next((s for s in result.scenarios if s.name == result.largest.get("scenario")), None)
    level_names = "; ".join(optimality.level_label(sc, k) for k in keys) if sc is not None else ""
    lines = [
        f"On {b['n']} defining hierarchies sampled evenly (outside transitions) from the "
        f"`{result.largest.get('source')}` run of **{result.largest.get('scenario')}**, each "
        "solved 3 times per method, fastest kept; medians in µs. *stack*: validating and "
        "stacking the levels; *Lk*: that level (closed form or one backend QP; iCAT: one "
        "`icat_task`); *min-norm*: the cascade's last level / iCAT's damping task; *other*: "
        "slack bookkeeping; *solve()*: the solver's own call.",
        "",
        table(header, rows),
        "",
        f"Levels: {level_names}.",
        "",
    ]
    if d.get("available"):
        fastest = (
            min((m["total_us"], n) for n, m in b["methods"].items() if n.startswith("cascade:"))
            if any(n.startswith("cascade:") for n in b["methods"])
            else None
        )
        ratio = (
            f" — {fastest[0] / d['wall_us']:.0f}× faster than the cascade on its fastest "
            f"backend (`{fastest[1]}`, {fmt(fastest[0], 'us')} µs)"
            if fastest and d["wall_us"] > 0
            else ""
        )
        lines.append(
            "**Yardstick — DAQP's hierarchical mode** (`daqp.solve(None, None, A, bupper, "
            "blower, sense=8, break_points)`, all levels in one C call) takes "
            f"{fmt(d['wall_us'], 'us')} µs "
            f"median per stack including the Python call ({fmt(d['internal_us'], 'us')} µs "
            f"inside DAQP){ratio}. It is a yardstick only: against the reference it is "
            f"lexicographically worse at {d['lex_worse_steps']} of {d['n']} stacks (largest "
            f"first-level gap {fmt(d['first_gap_max'], 'e')}), and DAQP's hierarchical mode is "
            "not reliable on rank-deficient stacks. The gap between the two is the price of the "
            "Python-level cascade (one SVD and a QP set-up per level)."
        )
    else:
        lines.append(f"DAQP hierarchical yardstick: not available ({d.get('reason', 'n/a')}).")
    ag = result.agreement
    if ag:
        lines.append("")
        lines.append(
            f"Reference cross-check on the same stacks ({ag.get('pair')}): max |Δ‖w_k‖²| = "
            f"{fmt(ag.get('max_abs_diff'), 'e')}, meaningful disagreements at "
            f"{ag.get('meaningful_steps')} of {ag.get('n')} stacks."
        )
    share = _time_share(result)
    if share:
        lines += ["", share]
    return "\n".join(lines) + "\n"


def _time_share(result) -> str:
    name = result.largest.get("scenario")
    parts = []
    for r in result.records:
        row = r.row
        if r.scenario != name or row["error"]:
            continue
        k, t, s = row["kinematics_median_us"], row["task_median_us"], row["solve_median_us"]
        tot = k + t + s
        if tot > 0:
            parts.append(
                f"`{r.solver}` {100 * k / tot:.0f} / {100 * t / tot:.0f} / {100 * s / tot:.0f}"
            )
    if not parts:
        return ""
    return (
        "Share of the median step spent in kinematics / task assembly / solve "
        f"({name}, whole run): " + "; ".join(parts) + "."
    )


# -- per exercise ------------------------------------------------------------------------------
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
    ("qp_calls_mean", "backend QPs per step (mean)", "g"),
]


def exercise_table(sc, rows: list[dict]) -> str:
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
        key = f"final_e_{name}"
        if any(key in r for r in rows):
            body.append([f"final error: {name}"] + [fmt(r.get(key)) for r in rows])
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


def _better(a, b, lower_is_better: bool, tol_abs: float, tol_rel: float = 0.01):
    """``+1`` if a is better, ``-1`` if b is, 0 if equal within tolerance, None if unknown."""
    if not (_isnum(a) and _isnum(b)) or math.isnan(a) or math.isnan(b):
        return None
    diff = a - b
    if abs(diff) <= max(tol_abs, tol_rel * max(abs(a), abs(b))):
        return 0
    return (1 if diff < 0 else -1) if lower_is_better else (1 if diff > 0 else -1)


def verdict(sc, icat: dict | None, cas: dict | None, all_rows: list[dict]) -> list[str]:
    """Bullets: which method did better, on what, by how much (iCAT vs the best cascade)."""
    if icat is None or cas is None:
        return ["Only one method ran on this exercise; see the table."]
    A, B = "iCAT", f"the cascade (`{cas['solver']}`)"
    wins = {A: [], B: []}
    out = []

    def name_of(sign):
        return A if sign > 0 else B

    for r in (icat, cas):
        if r.get("error"):
            out.append(
                f"**`{r['solver']}` failed** at t = {r.get('failed_at_s', math.nan):.3f} s: "
                f"{r['error']}"
            )
    if icat.get("error") or cas.get("error"):
        if not (icat.get("error") and cas.get("error")):
            winner = A if cas.get("error") else B
            out.insert(0, f"**Verdict**: better — {winner} (the other method failed to run).")
        else:
            out.insert(0, "**Verdict**: both methods failed to run.")
        errored = [r for r in all_rows if r["method"] == "cascade" and r.get("error")]
        if errored:
            out.append(
                "**Cascade backends that failed**: "
                + ", ".join(
                    f"`{r['solver']}` (t = {r.get('failed_at_s', 0):.3f} s)" for r in errored
                )
                + "."
            )
        return out

    def failed(r):
        return [c.name for c in sc.criteria if r.get(f"pass_{metrics.slug(c.name)}") is False]

    si, sb = bool(icat.get("success")), bool(cas.get("success"))
    n = len(sc.criteria)
    if si and sb:
        out.append(f"**Success**: both pass all {n} criteria.")
    elif si or sb:
        winner, loser = (A, cas) if si else (B, icat)
        wins[winner].append("success")
        out.append(
            f"**Success**: only {winner} passes; the other fails "
            + ", ".join(f"'{c}'" for c in failed(loser))
            + "."
        )
    else:
        out.append(
            f"**Success**: neither passes (iCAT fails {', '.join(map(repr, failed(icat)))}; "
            f"the cascade fails {', '.join(map(repr, failed(cas)))})."
        )

    ti, tb = icat.get("time_to_complete_s"), cas.get("time_to_complete_s")
    if _isnum(ti) and _isnum(tb) and not (math.isnan(ti) or math.isnan(tb)):
        s = _better(ti, tb, True, 2 * sc.dt, 0.0)
        if s == 0:
            out.append(f"**Mission time**: equal ({ti:.2f} s).")
        else:
            w = name_of(s)
            wins[w].append("mission time")
            d = abs(ti - tb)
            out.append(
                f"**Mission time**: {w} completes {d:.2f} s earlier "
                f"({min(ti, tb):.2f} s vs {max(ti, tb):.2f} s, −{100 * d / max(ti, tb):.0f} %)."
            )
    elif icat.get("mission_complete") or cas.get("mission_complete"):
        w = A if icat.get("mission_complete") else B
        wins[w].append("mission completion")
        out.append(f"**Mission time**: only {w} completes the mission within the horizon.")
    else:
        out.append(
            f"**Mission time**: neither completes the mission within the "
            f"{icat.get('horizon_s', 0):g} s horizon"
            + (" (quick mode: shortened horizon)." if icat.get("mode") == "quick" else ".")
        )

    safety = []
    for key, label, lower, tol, unit in (
        ("clearance_margin", "clearance margin", False, 1e-3, "m"),
        ("joint_margin", "joint-limit margin", False, 1e-3, "rad"),
        ("max_tilt", "max tilt", True, 1e-3, "rad"),
    ):
        s = _better(icat.get(key), cas.get(key), lower, tol)
        if s is None:
            continue
        a, b = icat[key], cas[key]
        if s == 0:
            safety.append(f"{label} equal ({a:.3g} {unit})")
        else:
            w = name_of(s)
            wins[w].append(label)
            safety.append(
                f"{label}: {w} by {abs(a - b):.3g} {unit} (iCAT {a:.3g}, cascade {b:.3g})"
            )
    if safety:
        out.append("**Safety**: " + "; ".join(safety) + ".")

    oi, ob = icat.get("opt_lex_optimal_pct"), cas.get("opt_lex_optimal_pct")
    if _isnum(oi) and _isnum(ob):
        s = _better(oi, ob, False, 0.5, 0.0)
        text = (
            f"**Optimality** (exact lexicographic optimum of each step's hierarchy): "
            f"the cascade is optimal at {ob:.1f} % of sampled steps, iCAT at {oi:.1f} %"
        )
        lvl = icat.get("opt_first_level")
        if lvl:
            label = _level_name(sc, lvl)
            g = icat.get("opt_first_gap_mean", math.nan)
            text += (
                f"; iCAT's first non-optimal level is most often {label}, mean gap "
                f"{g:.1e} (≈ {math.sqrt(max(g, 0)):.1e} rate residual)"
            )
        lvl_b = cas.get("opt_first_level")
        if lvl_b:
            text += f"; the cascade's first non-optimal level is {_level_name(sc, lvl_b)}"
        out.append(text + ".")
        if s:
            wins[name_of(s)].append("optimality")

    for key, where, win in (
        ("jump_transition_max", "across transitions", "continuity across transitions"),
        ("jump_steady_max", "outside transitions", "continuity outside transitions"),
    ):
        ji, jb = icat.get(key), cas.get(key)
        s = _better(ji, jb, True, 1e-6, 0.05)
        if s is None:
            continue
        if s == 0:
            out.append(f"**Continuity {where}**: equal (max ‖Δẏ‖∞ {ji:.3g}).")
            continue
        w = name_of(s)
        wins[w].append(win)
        loser = icat if w == B else cas
        at = loser.get("jump_max_at_s")
        when = (
            f"; the other's largest jump is at t = {at:.2f} s"
            if _isnum(at) and not math.isnan(at) and loser.get("jump_max") == max(ji, jb)
            else ""
        )
        out.append(
            f"**Continuity {where}**: {w} is smoother, max ‖Δẏ‖∞ {min(ji, jb):.3g} vs "
            f"{max(ji, jb):.3g} ({max(ji, jb) / max(min(ji, jb), 1e-12):.1f}× smaller){when}."
        )

    ti, tb = icat.get("step_median_us"), cas.get("step_median_us")
    s = _better(ti, tb, True, 5.0, 0.05)
    if s is not None:
        if s == 0:
            out.append(f"**Speed**: equal ({ti:.0f} µs median per step).")
        else:
            w = name_of(s)
            wins[w].append("speed")
            ratio = max(ti, tb) / max(min(ti, tb), 1e-9)
            out.append(
                f"**Speed**: {w} is {ratio:.1f}× faster per control step (median "
                f"{min(ti, tb):.0f} vs {max(ti, tb):.0f} µs; solve alone: iCAT "
                f"{icat['solve_median_us']:.0f}, cascade {cas['solve_median_us']:.0f} µs)."
            )

    backends = [r for r in all_rows if r["method"] == "cascade" and not r["error"]]
    if len(backends) > 1 or (backends and len(backends) < len(all_rows) - 1):
        passing = [r["solver"] for r in backends if r.get("success")]
        fastest = min(backends, key=lambda r: r["step_median_us"])
        slowest = max(backends, key=lambda r: r["step_median_us"])
        tt = [r.get("time_to_complete_s") for r in backends]
        tt = [t for t in tt if _isnum(t) and not math.isnan(t)]
        spread = f"; mission times span {max(tt) - min(tt):.3f} s" if len(tt) > 1 else ""
        errored = [r for r in all_rows if r["method"] == "cascade" and r.get("error")]
        if errored:
            spread += "; failed to run: " + ", ".join(
                f"`{r['solver']}` (t = {r.get('failed_at_s', 0):.3f} s)" for r in errored
            )
        inexact = [
            f"`{r['solver']}` ({r['opt_lex_optimal_pct']:.1f} %, first at "
            f"{_level_name(sc, r.get('opt_first_level'))}, max gap "
            f"{r.get('opt_first_gap_max', math.nan):.1e})"
            for r in backends
            if _isnum(r.get("opt_lex_optimal_pct"))
            and r["opt_lex_optimal_pct"] < 99.95
            and r.get("opt_first_level")
        ]
        exact = (
            "; not lexicographically optimal at every sampled step: " + ", ".join(inexact)
            if inexact
            else "; all lexicographically optimal at every sampled step"
        )
        out.append(
            f"**Cascade backends**: {len(passing)}/{len(backends)} pass; fastest "
            f"`{fastest['solver']}` ({fastest['step_median_us']:.0f} µs), slowest "
            f"`{slowest['solver']}` ({slowest['step_median_us']:.0f} µs){spread}{exact}."
        )
    summary = []
    for w in (B, A):
        if wins[w]:
            summary.append(f"{w} on {', '.join(wins[w])}")
    out.insert(
        0,
        "**Verdict**: better — " + ("; ".join(summary) if summary else "neither (a tie)") + ".",
    )
    return out


def _level_name(sc, key) -> str:
    if key in (None, ""):
        return "–"
    if key == "norm":
        return "min ‖ẏ‖"
    return optimality.level_label(sc, int(key))


def exercises_section(result) -> str:
    from .runner import best_cascade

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
            parts.append(f"![{sc.name}: iCAT vs cascade]({_rel(fig, result.out)})\n")
    return "\n".join(parts) + "\n"


# -- summary figure -----------------------------------------------------------------------------
def step_time_figure(result) -> Path | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = {
        s: (
            np.concatenate([r.step_time for r in result.records if r.solver == s] or [[]]),
            np.concatenate([r.solve_time for r in result.records if r.solver == s] or [[]]),
        )
        for s in result.solvers
    }
    data = {s: v for s, v in data.items() if v[0].size}
    if not data:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    labels = list(data)
    for ax, k, title in ((axes[0], 0, "whole control step"), (axes[1], 1, "solve only")):
        values = [np.clip(data[s][k] * 1e6, 1e-1, None) for s in labels]
        ax.boxplot(values, whis=(5, 95), showfliers=False, tick_labels=labels)
        for i, v in enumerate(values, start=1):
            ax.plot(i, np.max(v), marker="v", color="0.4", ms=5)
        if k == 0:
            ax.axhline(TARGET_CASCADE_US, color="tab:green", ls="--", lw=1, label="300 µs target")
            ax.axhline(TARGET_ICAT_US, color="tab:red", ls="--", lw=1, label="1 ms target")
        ax.set_yscale("log")
        ax.set_title(f"{title} (all exercises pooled)", fontsize=10)
        ax.tick_params(axis="x", rotation=25, labelsize=8)
        ax.grid(True, axis="y", which="both", lw=0.4, alpha=0.6)
    axes[0].set_ylabel("time per step (µs)")
    axes[0].legend(fontsize=8, loc="upper right")
    fig.suptitle(
        "Per-step time per solver: box = quartiles, whiskers = 5th–95th percentile, ▼ = max",
        fontsize=10,
    )
    fig.tight_layout()
    path = result.out / "figures" / "step_time.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def step_time_by_exercise_figure(result) -> Path | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [sc.name for sc in result.scenarios]
    if not names:
        return None
    fig, ax = plt.subplots(figsize=(max(6, 0.7 * len(names) + 3), 4.2))
    markers = "os^Dv<>P*X"
    for j, s in enumerate(result.solvers):
        ys = []
        for n in names:
            row = next((r.row for r in result.records if r.scenario == n and r.solver == s), None)
            ys.append(row.get("step_median_us", math.nan) if row and not row["error"] else math.nan)
        ax.plot(range(len(names)), ys, marker=markers[j % len(markers)], ls="", label=s)
    ax.set_xticks(range(len(names)), names, rotation=35, ha="right", fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("median step time (µs)")
    ax.grid(True, which="both", lw=0.4, alpha=0.6)
    ax.legend(fontsize=8, ncol=3)
    ax.set_title("Median time per control step, per exercise and solver", fontsize=10)
    fig.tight_layout()
    path = result.out / "figures" / "step_time_by_exercise.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# -- the report -------------------------------------------------------------------------------
def definitions_section(result) -> str:
    every = result.opt_every
    sampled = "every step" if every == 1 else f"every {every}th step"
    return f"""\
* **Success**: every criterion of the scenario file passes; criteria are the same for every
  solver and never adjusted.
* **Optimality gap** of level k at a step: `‖w_k(ẏ)‖² − ‖w_k(ẏ*)‖²`, where `w_k(x)` is the slack
  of level k's rows at x (`hierarchy.stack(level).residual(x)`; equality rows `Jx − b`,
  inequality rows the distance of `Jx` to `[lower, upper]`), ẏ the solver's answer to the step's
  defining hierarchy (the current action in QP form; for the Q10 coordination scheme, the
  whole-hierarchy solve) and ẏ* an independent exact reference: the cascade on quadprog
  (the cascade on ProxQP at tolerance 1e-10 when checking `cascade:quadprog`). The last row,
  `min ‖ẏ‖²`, is the minimum-norm level (iCAT's damping task). Sampled at **{sampled}**
  outside transitions.
* **Meaningful** gap: `|gap| > {optimality.GAP_ABS_TOL:g} + {optimality.GAP_REL_TOL:g}·‖w_k*‖²`.
  The absolute part is in squared task-rate units: a residual of 1e-4 m/s (or rad/s) over one
  5 ms step moves the robot by 0.5 µm, and the references agree far below it (cross-check in
  the time-breakdown section). **Lexicographic reading**: the first level (in priority order)
  with a meaningful gap decides; a positive gap there means the solver is worse; gaps of lower
  levels are then not comparable (a solver that gives up accuracy high up may do better below),
  so they are reported without a verdict. *lex-optimal* = not worse: no meaningful gap, or
  the first meaningful gap is negative — a *trade* when a higher level lost a sub-tolerance
  amount for it (iCAT's regularisation does this), otherwise a sign that the reference was not
  exact (counted as *steps beating every reference*; the fallback reference is then consulted).
  For iCAT the gaps measure how far its regularised, activation-weighted pseudo-inverses are
  from the exact lexicographic optimum of the same rows; for the cascade they measure the
  backend's accuracy.
* **Transitions**: while two actions are blended (the cascade blends the two hierarchies'
  solutions, iCAT phases activations) no single hierarchy defines the step, so those steps are
  excluded from the gaps (`opt_skipped_transition` in results.csv counts them).
* **Continuity**: `max ‖ẏ(t+dt) − ẏ(t)‖∞` of the logged command; *across transitions* = the
  differences ending inside a transition window (the first is the switch itself).
* **Clearance margin**: smallest `clearance − h_min` (true clearance `z − z_floor`) over the
  steps of the actions holding the minimum-altitude task, from the first step where the
  clearance reached `h_min`; negative = violated (or, if never reached, how far short it stayed).
* **Time per step**: wall time of kinematics + task assembly + solve, per step (`step_time`);
  *solve* = solver calls only. Each (exercise, solver) run is preceded by a discarded
  {0.05:g} s warm-up run. One run at a time; nothing else of the benchmark runs in parallel.
"""


def machine_section(result) -> str:
    m = result.machine_start
    rows = [
        ["date", m["date_utc"]],
        ["CPU", m["cpu"]],
        ["cores (usable)", f"{m['cores']} ({m['cores_usable']})"],
        ["load average 1/5/15 min", f"{m['load_average']} (start), {result.load_end} (end)"],
        ["OS", m["os"]],
        ["Python", m["python"]],
        ["BLAS", m["blas"]],
        ["threads", ", ".join(f"{k}={v}" for k, v in m["threads"].items())],
        ["hqp", f"{m['hqp']} (git {m['git']})"],
    ]
    rows += [[p, v] for p, v in m["packages"].items()]
    backends = table(
        ["backend", "version", "benchmarked"],
        [
            [b, v, "yes" if f"cascade:{b}" in result.solvers else "no"]
            for b, v in m["backends"].items()
        ],
        "lll",
    )
    text = table(["", ""], rows, "ll") + "\n\nQP backends (`hqp.cli.backend_versions()`):\n\n"
    text += backends + "\n"
    if result.skipped_backends:
        text += "\nInstalled backends left out (failed the probe hierarchy):\n\n"
        text += "\n".join(f"- `{b}`: {why}" for b, why in result.skipped_backends.items()) + "\n"
    return text


def render(result, figures: dict) -> str:
    mode = "quick" if result.quick else "full"
    lines = [
        f"# hqp benchmark ({mode})",
        "",
        f"Reproduce with: `{result.command}`",
        "",
        f"{len(result.scenarios)} exercise(s) × {len(result.solvers)} solver(s) "
        f"({', '.join(f'`{s}`' for s in result.solvers)}); total wall time "
        f"{result.wall_s / 60:.1f} min on {result.machine_start['cpu']} "
        f"({result.machine_start['cores_usable']} usable cores).",
        "",
        "## Aggregate",
        "",
        aggregate_table(result),
        "",
    ]
    if result.quick:
        lines += [
            "> **Quick mode**: every exercise ran on its shortened horizon (`quick_duration`). "
            "The success criteria are written for the full mission, so most fail here by "
            "design; compare the methods on the other columns, and run `hqp bench` without "
            "`--quick` for the verdicts on success.",
            "",
        ]
    if result.skipped_scenarios:
        lines += ["> **Scenario files that did not load (skipped)**:", ">"]
        lines += [f"> - `{k}`: {v}" for k, v in result.skipped_scenarios.items()]
        lines.append("")
    if figures.get("step_time"):
        lines += [f"![per-step time per solver]({_rel(figures['step_time'], result.out)})", ""]
    if figures.get("by_exercise"):
        lines += [f"![median step time per exercise]({_rel(figures['by_exercise'], result.out)})"]
        lines.append("")
    lines += [
        "## Speed targets",
        "",
        speed_section(result),
        "## Where the time goes",
        "",
        breakdown_section(result),
        "## Exercises",
        "",
        exercises_section(result),
        "## Definitions",
        "",
        definitions_section(result),
        "## Files",
        "",
        "- `results.csv`: one row per (exercise, solver); every column is defined above "
        "(`crit_*` criterion values, `pass_*` their verdicts, `t_done_*` action end times, "
        "`final_e_*` final task errors, `gap_L*_mean/max` per-level gaps; times in µs).",
        "- `optimality.csv`: one row per (exercise, solver, level): n, mean/max/min gap, steps "
        "with a meaningful gap, steps where it was the first, mean ‖w_k‖² of solver and reference.",
        "- `summary.json`: configuration, machine, time breakdown, DAQP yardstick.",
        "- `figures/`: `compare_<exercise>.png` (iCAT vs best cascade, side by side), "
        "`step_time.png`, `step_time_by_exercise.png`.",
        "",
        "## Machine and versions",
        "",
        machine_section(result),
    ]
    return "\n".join(lines)


def write(result, plots: bool = True) -> Path:
    figures = {}
    if plots:
        for key, fn in (
            ("step_time", step_time_figure),
            ("by_exercise", step_time_by_exercise_figure),
        ):
            try:
                figures[key] = fn(result)
            except Exception as exc:  # a figure must never cost the report
                print(f"hqp bench: figure {key} failed: {exc}")
    path = result.out / "report.md"
    path.write_text(render(result, figures))
    return path
