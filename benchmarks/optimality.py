"""Per-level optimality gap of a solver's answers against an exact lexicographic reference.

At a sampled step, the step's **defining hierarchy** (the current action's levels in QP form,
``StepResult.levels``) is re-solved by an independent accurate reference (see
:func:`benchmarks.solvers.reference_for`). For each level ``k``, with ``w_k(x)`` the slack
``hierarchy.stack(level).residual(x)``::

    gap_k = ‖w_k(ẏ)‖² − ‖w_k(ẏ*)‖²

where ``ẏ`` is the solver's answer to that hierarchy (its first solve of the step: for the Q10
coordination scheme, the whole-hierarchy solve) and ``ẏ*`` the reference's. A last "level" is
``‖ẏ‖²`` (the minimum-norm level of docs/cascade.md, iCAT's damping task).

**Lexicographic reading.** Levels are compared in priority order: the first level whose gap
is *meaningful* (``|gap_k| > GAP_ABS_TOL + GAP_REL_TOL·‖w_k*‖²``) decides. A positive gap there
means the solver is lexicographically **worse** at that step; lower levels are then not
comparable (a solver that gives up on level k may well beat the reference below it, so their
gaps are reported but carry no verdict). A step is *lex-optimal* when it is not worse: either
no gap is meaningful (``opt_exact_pct``), or the first meaningful gap is negative. A negative
first gap is a **trade** (``opt_traded``) when a higher level lost a sub-tolerance amount (the
solver bought a lower level's gain with a loss the tolerance calls nothing — typical of iCAT's
regularisation); otherwise the reference itself was not exact (``opt_ref_worse``, should be
0). At such a step the fallback reference (the cascade on another backend) is consulted and
the lexicographically better of the two reference answers is used (``opt_ref_fallback``).

**Why those tolerances.** ``GAP_ABS_TOL = 1e-8`` (squared task-rate units): the reference's own
accuracy is ~1e-10 (ε-regularisation 1e-10 of the cascade, feasibility tolerance 1e-10, ProxQP
at 1e-10), and a rate residual of 1e-4 (m/s or rad/s) over one 5 ms step moves the robot by
0.5 µm, physically nothing. The relative term ``1e-6·‖w_k*‖²`` absorbs round-off on levels with
a large unavoidable slack.

**Transitions.** While the mission blends two actions (cascade: ``ẏ = (1−s)ẏ_old + s ẏ_new``;
iCAT: sequencing activations), no single hierarchy defines the step, so those steps are skipped
and counted (``opt_skipped_transition``).

Levels are identified by their index in the scenario's **unified hierarchy** (``L1`` … highest
first), so that the same key means the same tasks in every action.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from hqp import hierarchy

from .metrics import transition_mask

GAP_ABS_TOL = 1e-8
GAP_REL_TOL = 1e-6
#: Below this (relative) a gap is round-off, not a loss (used to tell a trade from a win).
FLOAT_NOISE = 1e-13
NORM_KEY = "norm"


def unified_index(scenario) -> dict[str, int]:
    """Task name → 1-based level of the scenario's unified hierarchy."""
    return {name: k for k, level in enumerate(scenario.hierarchy, start=1) for name in level}


def level_label(scenario, key) -> str:
    if key == NORM_KEY:
        return "min ‖ẏ‖"
    return f"L{key}: " + ", ".join(scenario.hierarchy[int(key) - 1])


def squared_residuals(levels, x) -> list[float]:
    """``[‖w_1(x)‖², …, ‖w_p(x)‖², ‖x‖²]``."""
    out = []
    for level in levels:
        w = hierarchy.stack(level).residual(x)
        out.append(float(w @ w))
    out.append(float(x @ x))
    return out


def meaningful(gap: float, ref_value: float) -> bool:
    return abs(gap) > GAP_ABS_TOL + GAP_REL_TOL * abs(ref_value)


@dataclass
class StepGap:
    keys: list  # unified level index per level, then NORM_KEY
    gaps: list[float]
    residuals: list[float]
    ref_residuals: list[float]
    first: int | None  # position (in keys) of the first meaningful gap, None if optimal

    @property
    def first_key(self):
        return None if self.first is None else self.keys[self.first]

    @property
    def first_gap(self) -> float:
        return 0.0 if self.first is None else self.gaps[self.first]

    @property
    def kind(self) -> str:
        """``equal`` (no meaningful gap), ``worse`` (first meaningful gap > 0), ``traded``
        (first meaningful gap < 0, bought with a sub-tolerance loss at a higher level) or
        ``better`` (first meaningful gap < 0 and no higher level lost anything: the reference
        was not exact)."""
        if self.first is None:
            return "equal"
        if self.first_gap > 0:
            return "worse"
        above = zip(self.gaps[: self.first], self.ref_residuals[: self.first], strict=True)
        return "traded" if any(g > FLOAT_NOISE * (1 + abs(r)) for g, r in above) else "better"


def lex_compare(a: list[float], b: list[float]) -> int:
    """Sign of the first meaningful difference of residual vectors ``a − b`` (0: equal)."""
    for x, y in zip(a, b, strict=True):
        if meaningful(x - y, y):
            return 1 if x > y else -1
    return 0


def step_gap(levels, x, references, index: dict[str, int]) -> tuple[StepGap, bool]:
    """Compare ``x`` on ``levels`` with the reference's solution of the same levels.

    ``references``: one solver, or a list tried in order — the next one is consulted only when
    ``x`` beats the current reference lexicographically, and the lexicographically best
    reference answer is kept. Returns the gaps and whether a fallback reference was used.
    """
    chain = list(references) if isinstance(references, list | tuple) else [references]
    r_sol = squared_residuals(levels, np.asarray(x, dtype=float))
    r_ref, fallback, error = None, False, None
    for k, reference in enumerate(chain):
        try:
            r = squared_residuals(levels, reference.solve(levels).x)
        except Exception as exc:  # try the next reference
            error = exc
            continue
        if r_ref is None or lex_compare(r, r_ref) < 0:
            fallback = fallback or (r_ref is not None or k > 0)
            r_ref = r
        if lex_compare(r_sol, r_ref) >= 0:
            break
    if r_ref is None:
        raise error if error is not None else ValueError("no reference")
    gaps = [a - b for a, b in zip(r_sol, r_ref, strict=True)]
    keys = [index.get(level[0].name, k + 1) for k, level in enumerate(levels)] + [NORM_KEY]
    flags = [meaningful(g, r) for g, r in zip(gaps, r_ref, strict=True)]
    first = flags.index(True) if any(flags) else None
    return StepGap(keys, gaps, r_sol, r_ref, first), fallback


def sample_indices(n_steps: int, every: int, skip: np.ndarray) -> np.ndarray:
    idx = np.arange(0, n_steps, max(1, int(every)))
    return idx[~skip[idx]] if idx.size else idx


def evaluate_run(traj, scenario, reference, every: int = 1) -> tuple[dict, list[dict]]:
    """Gaps of a run at every ``every``-th step outside transitions.

    ``reference``: a solver or a list (reference, fallback), see :func:`step_gap`.

    Returns ``(summary, per_level)``: ``summary`` is flat (for results.csv); ``per_level`` has one
    row per level key with ``n``, ``mean``, ``max``, ``min``, ``meaningful`` (steps where that
    level's gap is meaningful), ``first`` (steps where it is the first meaningful one) and the
    mean squared residuals of the solver and the reference.
    """
    n = len(traj.steps)
    chain = list(reference) if isinstance(reference, list | tuple) else [reference]
    chain = [r for r in chain if r is not None]
    names = [f"cascade:{r.backend}" for r in chain]
    summary = {"opt_every": int(every), "opt_reference": " then ".join(names)}
    reference = chain
    if not chain or n == 0:
        summary.update(opt_sampled=0, opt_note="no reference or no kept steps")
        return summary, []
    in_tr = transition_mask(traj, scenario)[:n]
    idx = sample_indices(n, every, in_tr)
    summary["opt_skipped_transition"] = int(
        np.count_nonzero(in_tr[:: max(1, int(every))]) if n else 0
    )
    index = unified_index(scenario)
    records: list[StepGap] = []
    failures = fallbacks = 0
    for i in idx:
        step = traj.steps[int(i)]
        if not step.levels or not step.solutions:
            continue
        try:
            record, used_fallback = step_gap(step.levels, step.solutions[0].x, reference, index)
        except Exception:  # a reference failure must not abort the benchmark; count it
            failures += 1
            continue
        records.append(record)
        fallbacks += used_fallback
    summary["opt_sampled"] = len(records)
    summary["opt_ref_failures"] = failures
    summary["opt_ref_fallback"] = fallbacks
    if not records:
        return summary, []
    summary.update(_verdicts(records))
    per_level = _per_level(records, scenario)
    for p in per_level:
        summary[f"gap_{p['level']}_mean"] = p["mean"]
        summary[f"gap_{p['level']}_max"] = p["max"]
    return summary, per_level


def _verdicts(records: list[StepGap]) -> dict:
    """The run's lexicographic verdicts: lex-optimal share, trades, first non-optimal level."""
    kinds = Counter(r.kind for r in records)
    worse = [r for r in records if r.kind == "worse"]
    firsts = Counter(str(r.first_key) for r in worse)
    fg = np.array([r.first_gap for r in worse]) if worse else np.zeros(0)
    return {
        "opt_lex_optimal_pct": 100.0 * (len(records) - len(worse)) / len(records),
        "opt_exact_pct": 100.0 * kinds["equal"] / len(records),
        "opt_traded": kinds["traded"],
        "opt_first_level": firsts.most_common(1)[0][0] if firsts else "",
        "opt_first_gap_mean": float(fg.mean()) if fg.size else 0.0,
        "opt_first_gap_max": float(fg.max()) if fg.size else 0.0,
        "opt_ref_worse": kinds["better"],
    }


def _per_level(records: list[StepGap], scenario) -> list[dict]:
    """One row per level key (unified index, then the norm): gap statistics over the run."""
    per_key: dict = {}
    for r in records:
        for pos, key in enumerate(r.keys):
            d = per_key.setdefault(key, {"g": [], "rs": [], "rr": [], "m": 0, "first": 0})
            d["g"].append(r.gaps[pos])
            d["rs"].append(r.residuals[pos])
            d["rr"].append(r.ref_residuals[pos])
            d["m"] += meaningful(r.gaps[pos], r.ref_residuals[pos])
            d["first"] += r.first == pos
    out = []
    for key in sorted(per_key, key=lambda k: (k == NORM_KEY, k if k != NORM_KEY else 0)):
        d = per_key[key]
        g = np.asarray(d["g"])
        out.append(
            {
                "level": "norm" if key == NORM_KEY else f"L{key}",
                "tasks": level_label(scenario, key),
                "n": int(g.size),
                "mean": float(g.mean()),
                "max": float(g.max()),
                "min": float(g.min()),
                "meaningful": int(d["m"]),
                "first": int(d["first"]),
                "residual_mean": float(np.mean(d["rs"])),
                "ref_residual_mean": float(np.mean(d["rr"])),
            }
        )
    return out


def reference_agreement(stacks, ref_a, ref_b) -> dict:
    """How closely two references agree on ``stacks``: max |Δ‖w_k‖²| and meaningful steps."""
    worst, disagree, n = 0.0, 0, 0
    for levels in stacks:
        try:
            a = squared_residuals(levels, ref_a.solve(levels).x)
            b = squared_residuals(levels, ref_b.solve(levels).x)
        except Exception:
            continue
        n += 1
        diffs = [x - y for x, y in zip(a, b, strict=True)]
        worst = max(worst, max(abs(d) for d in diffs))
        disagree += any(meaningful(d, y) for d, y in zip(diffs, b, strict=True))
    return {"n": n, "max_abs_diff": worst if n else math.nan, "meaningful_steps": disagree}
