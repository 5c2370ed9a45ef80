"""``report.md``: the comparison a reader wants first, then the details, then the machine.

Layout: aggregate table (success rate, shifted geometric mean of step time), speed targets on
the largest exercise hierarchy, where the time goes (per level, and DAQP's hierarchical mode as
a yardstick), one section per exercise (:mod:`benchmarks.exercises`: a verdict — which method
did better, on what, by how much — then the full table and the side-by-side figure), the
definitions, and the machine and version information with the exact command. Everything is
read from the stored results (:func:`benchmarks.results.load`), so a report can be rebuilt.
"""

from __future__ import annotations

import math

from hqp.scenarios.solvers import MISSION_DAMPING

from . import optimality, speed_table
from .exercises import exercises_section
from .format import fmt, rel, table
from .metrics import SGM_SHIFT_US
from .pairs import WARMUP_S
from .render_levels import status_table
from .stats import aggregate, time_shares
from .targets import TARGET_CASCADE_US, TARGET_ICAT_US


def _passed_cell(a: dict) -> str:
    """``k/n judged`` (runs with a verdict only), or that no run was judged (quick horizons)."""
    errored = f" ({a['errors']} errored)" if a["errors"] else ""
    errored += f" ({a['stopped']} stopped)" if a.get("stopped") else ""
    if not a["judged"]:
        return "not judged (quick)" + errored
    return f"{a['passed']}/{a['judged']} judged" + errored


def aggregate_table(result) -> str:
    agg, n_common = aggregate(result)
    rows = []
    for a in agg:
        rows.append(
            [
                f"`{a['solver']}`",
                _passed_cell(a),
                fmt(a["success_rate"], "pct"),
                f"{fmt(a['sgm_step_rel'], 'g')} ({fmt(a['sgm_step_us'], 'us')} µs)",
                f"{fmt(a['sgm_solve_rel'], 'g')} ({fmt(a['sgm_solve_us'], 'us')} µs)",
                f"{fmt(a['pooled_median_us'], 'us')} / {fmt(a['pooled_p95_us'], 'us')}",
                fmt(a["lex_optimal_pct"], "pct"),
                fmt(a["jump_transition_median"]),
                fmt(a["fallbacks"]),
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
        "fallback levels",
    ]
    note = (
        f"Shifted geometric mean (SGM) with shift **{SGM_SHIFT_US:g} µs** of each exercise's "
        f"median per-step time, over the {n_common} exercises every solver ran without error, "
        "as qpbenchmark aggregates run times: `SGM = exp(mean(log(t + s))) − s`; the ×best "
        "column is `(SGM + s)/(SGM_best + s)` (1 = fastest). *lex-optimal steps*: share of the "
        "sampled steps (outside transitions) where the solver is not meaningfully worse than "
        "the exact reference at the first level where they differ. "
        "*transition jump*: median over exercises of `max ‖ẏ(t+dt) − ẏ(t)‖∞` across transitions. "
        "*fallback levels*: levels, over every step of every run, that the solver answered by "
        "a fallback instead of its first method (`Solution.fallbacks`). "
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


def _breakdown_table(result) -> str:
    b, d = result.breakdown, result.daqp
    keys = b["levels"]
    header = ["method"] + [f"L{k}" for k in keys] + ["min-norm", "other", "solve()", "p95"]
    header += ["active rows"]
    rows = []
    for name, m in b["methods"].items():
        active = m.get("active_rows", {})
        rows.append(
            [f"`{name}`"]
            + [fmt(m["level_us"].get(k, math.nan), "us") for k in keys]
            + [fmt(m["norm_us"], "us"), fmt(m["other_us"], "us")]
            + [f"**{fmt(m['total_us'], 'us')}**", fmt(m["total_p95_us"], "us")]
            + [" / ".join(fmt(active.get(k, math.nan)) for k in keys) if active else "–"]
        )
    if d.get("available"):
        rows.append(
            ["DAQP hierarchical (yardstick)"]
            + ["–"] * len(keys)
            + ["–", "–", f"**{fmt(d['wall_us'], 'us')}**", fmt(d["wall_p95_us"], "us"), "–"]
        )
    return table(header, rows)


def _yardstick_text(result) -> str:
    b, d = result.breakdown, result.daqp
    if not d.get("available"):
        return f"DAQP hierarchical yardstick: not available ({d.get('reason', 'n/a')})."
    cascades = [(m["total_us"], n) for n, m in b["methods"].items() if n.startswith("cascade:")]
    fastest = min(cascades) if cascades else None
    ratio = (
        f" — {fastest[0] / d['wall_us']:.0f}× faster than the cascade on its fastest "
        f"backend (`{fastest[1]}`, {fmt(fastest[0], 'us')} µs)"
        if fastest and d["wall_us"] > 0
        else ""
    )
    return (
        "**Yardstick — DAQP's hierarchical mode** (`daqp.solve(None, None, A, bupper, "
        "blower, sense=8, break_points)`, all levels in one C call) takes "
        f"{fmt(d['wall_us'], 'us')} µs "
        f"median per stack including the Python call ({fmt(d['internal_us'], 'us')} µs "
        f"inside DAQP){ratio}. It is a yardstick only: against the reference it is "
        f"lexicographically worse at {d['lex_worse_steps']} of {d['n']} stacks (largest "
        f"first-level gap {fmt(d['first_gap_max'], 'e')}), and DAQP's hierarchical mode is "
        "not reliable on rank-deficient stacks. The gap between the two is the price of the "
        "cascade's Python call (validation, stacking, the `Solution`) and, on the reference "
        "path, its per-level set-up; the per-exercise ratios are in *Speed per exercise*."
    )


def breakdown_section(result) -> str:
    b = result.breakdown
    if not b or not b.get("methods"):
        return "No stacks were sampled.\n"
    sc = next((s for s in result.scenarios if s.name == result.largest.get("scenario")), None)
    keys = b["levels"]
    level_names = "; ".join(optimality.level_label(sc, k) for k in keys) if sc is not None else ""
    lines = [
        f"On {b['n']} defining hierarchies sampled evenly (outside transitions) from the "
        f"`{result.largest.get('source')}` run of **{result.largest.get('scenario')}**, each "
        f"solved {b.get('repeats', 3)} times per method, fastest kept; medians in µs. The "
        "per-level times are the solver's own (`Solution.level_times`): *Lk* that level "
        "(closed form or one backend QP; iCAT: one `icat_task`), *min-norm* the cascade's last "
        "level / iCAT's damping task, *other* the rest of the call (validating, stacking, "
        "slack bookkeeping); *solve()* the whole call; *active rows* the median number of "
        "active inequality rows per level (`Solution.active_sets`). A solver that does not "
        "report them leaves those cells empty.",
        "",
        _breakdown_table(result),
        "",
        f"Levels: {level_names}.",
        "",
    ]
    states = status_table(b)
    if states:
        lines += [states, ""]
    lines.append(_yardstick_text(result))
    ag = result.agreement
    if ag:
        lines.append("")
        lines.append(
            f"Reference cross-check on the same stacks ({ag.get('pair')}): max |Δ‖w_k‖²| = "
            f"{fmt(ag.get('max_abs_diff'), 'e')}, meaningful disagreements at "
            f"{ag.get('meaningful_steps')} of {ag.get('n')} stacks."
        )
    share = time_share(result)
    if share:
        lines += ["", share]
    return "\n".join(lines) + "\n"


def time_share(result) -> str:
    name = result.largest.get("scenario")
    shares = time_shares(result, name)
    if not shares:
        return ""
    parts = [f"`{s}` {k:.0f} / {t:.0f} / {v:.0f}" for s, (k, t, v) in shares.items()]
    return (
        "Share of the median step spent in kinematics / task assembly / solve "
        f"({name}, whole run): " + "; ".join(parts) + "."
    )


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
  {WARMUP_S:g} s warm-up run (imports, numba's compile or cache load), timed apart in the
  `warmup_*` columns and never part of the step times. One run at a time per worker.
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


FILES = """\
- `results.csv`: one row per (exercise, solver); every column is defined above and in
  `results.schema.json` next to it (unit and meaning of each column: `crit_*` criterion values,
  `pass_*` their verdicts, `t_done_*` action end times, `final_value_*` final task values,
  `gap_L*_mean/max` per-level gaps; times in µs).
- `optimality.csv` (and `optimality.schema.json`): one row per (exercise, solver, level): n,
  mean/max/min gap, steps with a meaningful gap, steps where it was the first, mean ‖w_k‖² of
  solver and reference.
- `step_times.parquet`: every step's `step_time` and `solve_time` (s) per (exercise, solver).
- `summary.json`: configuration, machine, time breakdown, DAQP yardstick, scenario files.
- `figures/`: `compare_<exercise>.png` (iCAT vs best cascade, side by side), `step_time.png`,
  `step_time_by_exercise.png`.

`hqp bench report DIR` rebuilds this page from those files.
"""


def _header(result, figures: dict) -> list[str]:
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
        "Which exercises fail for which solver, and why, with the measured numbers: "
        "[docs/fidelity.md](../docs/fidelity.md#which-exercises-fail-for-which-solver-and-why) "
        "(in the repository).",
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
        lines += [f"![per-step time per solver]({rel(figures['step_time'], result.out)})", ""]
    if figures.get("by_exercise"):
        lines += [f"![median step time per exercise]({rel(figures['by_exercise'], result.out)})"]
        lines.append("")
    return lines


def render(result, figures: dict) -> str:
    """The whole ``report.md`` of ``result`` (a :class:`benchmarks.results.BenchResult`)."""
    sections = [
        ("Speed targets", speed_section),
        ("Speed per exercise", speed_table.speed_section),
        ("Where the time goes", breakdown_section),
        ("Exercises", exercises_section),
        ("Definitions", definitions_section),
    ]
    lines = _header(result, figures)
    for title, section in sections:
        lines += [f"## {title}", "", section(result)]
    lines += ["## Files", "", FILES, "## Machine and versions", "", machine_section(result)]
    return "\n".join(lines)
