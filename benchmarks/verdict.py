"""Who did better on an exercise, iCAT or the best cascade backend — on what, by how much.

Each aspect is compared by :func:`better` with its own named tolerance (below): two values
closer than ``max(abs, rel·max(|a|, |b|))`` are a tie. The tolerances are set on purpose, not
fitted to results: they are the resolution below which a difference carries no meaning for a
5 ms control loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import metrics, optimality
from .format import finite, isnum, num


@dataclass(frozen=True)
class Tolerance:
    """A tie when ``|a − b| ≤ max(abs, rel·max(|a|, |b|))``."""

    abs: float
    rel: float = 0.01


#: Mission time: two control steps (× the scenario's dt), no relative part.
MISSION_TIME_STEPS = 2
#: Safety margins (m or rad): 1 mm / 1 mrad.
SAFETY = Tolerance(1e-3)
#: Share of lex-optimal steps: half a percentage point.
OPTIMALITY = Tolerance(0.5, 0.0)
#: Command jumps ‖Δẏ‖∞: 1e-6 (m/s or rad/s), or 5 %.
CONTINUITY = Tolerance(1e-6, 0.05)
#: Median step time: 5 µs or 5 % (the machine is shared).
SPEED = Tolerance(5.0, 0.05)
#: Below this share of lex-optimal steps a backend is listed as not exact (%).
EXACT_PCT = 99.95

ICAT = "iCAT"


def better(a, b, lower_is_better: bool, tol: Tolerance) -> int | None:
    """``+1`` if a is better, ``-1`` if b is, 0 if equal within ``tol``, None if unknown."""
    if not (finite(a) and finite(b)):
        return None
    diff = a - b
    if abs(diff) <= max(tol.abs, tol.rel * max(abs(a), abs(b))):
        return 0
    return (1 if diff < 0 else -1) if lower_is_better else (1 if diff > 0 else -1)


def level_name(sc, key) -> str:
    if key in (None, ""):
        return "–"
    if key == "norm":
        return "min ‖ẏ‖"
    return optimality.level_label(sc, int(key))


class _Judge:
    """Collects the bullets and which side won what."""

    def __init__(self, sc, icat: dict, cas: dict, all_rows: list[dict]):
        self.sc, self.icat, self.cas, self.rows = sc, icat, cas, all_rows
        self.cascade = f"the cascade (`{cas['solver']}`)"
        self.wins: dict[str, list[str]] = {ICAT: [], self.cascade: []}
        self.out: list[str] = []

    def name_of(self, sign: int) -> str:
        return ICAT if sign > 0 else self.cascade

    def win(self, sign: int, what: str) -> str:
        winner = self.name_of(sign)
        self.wins[winner].append(what)
        return winner

    def failed_criteria(self, r: dict) -> list[str]:
        return [c.name for c in self.sc.criteria if r.get(f"pass_{metrics.slug(c.name)}") is False]

    def errored_cascades(self) -> str:
        errored = [r for r in self.rows if r["method"] == "cascade" and r.get("error")]
        return ", ".join(f"`{r['solver']}` (t = {r.get('failed_at_s', 0):.3f} s)" for r in errored)

    # -- aspects -----------------------------------------------------------------------------
    def success(self) -> None:
        icat, cas = self.icat, self.cas
        if not isinstance(icat.get("success"), bool) and not isinstance(cas.get("success"), bool):
            self.out.append("**Success**: not judged (quick horizon: the criteria speak of the "
                            "whole mission).")  # fmt: skip
            return
        si, sb = bool(icat.get("success")), bool(cas.get("success"))
        if si and sb:
            self.out.append(f"**Success**: both pass all {len(self.sc.criteria)} criteria.")
        elif si or sb:
            winner = self.win(1 if si else -1, "success")
            loser = cas if si else icat
            failed = ", ".join(f"'{c}'" for c in self.failed_criteria(loser))
            self.out.append(f"**Success**: only {winner} passes; the other fails {failed}.")
        else:
            self.out.append(
                f"**Success**: neither passes (iCAT fails "
                f"{', '.join(map(repr, self.failed_criteria(icat)))}; "
                f"the cascade fails {', '.join(map(repr, self.failed_criteria(cas)))})."
            )

    def mission_time(self) -> None:
        icat, cas = self.icat, self.cas
        ti, tb = num(icat, "time_to_complete_s"), num(cas, "time_to_complete_s")
        if finite(ti) and finite(tb):
            s = better(ti, tb, True, Tolerance(MISSION_TIME_STEPS * self.sc.dt, 0.0))
            if not s:  # both finite: never None
                self.out.append(f"**Mission time**: equal ({ti:.2f} s).")
                return
            w, d = self.win(s, "mission time"), abs(ti - tb)
            self.out.append(
                f"**Mission time**: {w} completes {d:.2f} s earlier "
                f"({min(ti, tb):.2f} s vs {max(ti, tb):.2f} s, −{100 * d / max(ti, tb):.0f} %)."
            )
        elif icat.get("mission_complete") or cas.get("mission_complete"):
            w = self.win(1 if icat.get("mission_complete") else -1, "mission completion")
            self.out.append(f"**Mission time**: only {w} completes the mission within the horizon.")
        else:
            goals = self.goals_reached()
            if goals:  # a last action with no trigger never "completes": say when goals held
                self.out.append(f"**Goals**: {goals}.")
                return
            quick = " (quick mode: shortened horizon)." if icat.get("mode") == "quick" else "."
            self.out.append(
                f"**Mission time**: neither completes the mission within the "
                f"{icat.get('horizon_s', 0):g} s horizon" + quick
            )

    def goals_reached(self) -> str:
        """When each ``final_*`` criterion began to hold for good, per method (docs/fidelity.md)."""
        parts = []
        for c in self.sc.criteria:
            if not c.metric.startswith("final_"):
                continue
            key = f"reached_{metrics.slug(c.name)}"
            ti, tb = num(self.icat, key), num(self.cas, key)
            if not (finite(ti) or finite(tb)):
                continue
            at = [f"{who} at {t:.2f} s" if finite(t) else f"{who} never"
                  for who, t in (("iCAT", ti), ("the cascade", tb))]  # fmt: skip
            parts.append(f"{c.name}: " + ", ".join(at))
        return "; ".join(parts)

    def safety(self) -> None:
        parts = []
        for key, label, lower, unit in (
            ("clearance_margin", "clearance margin", False, "m"),
            ("joint_margin", "joint-limit margin", False, "rad"),
            ("max_tilt", "max tilt", True, "rad"),
        ):
            a, b = num(self.icat, key), num(self.cas, key)
            s = better(a, b, lower, SAFETY)
            if s is None:
                continue
            if s == 0:
                parts.append(f"{label} equal ({a:.3g} {unit})")
            else:
                w = self.win(s, label)
                parts.append(
                    f"{label}: {w} by {abs(a - b):.3g} {unit} (iCAT {a:.3g}, cascade {b:.3g})"
                )
        if parts:
            self.out.append("**Safety**: " + "; ".join(parts) + ".")

    def optimality(self) -> None:
        icat, cas = self.icat, self.cas
        if not (isnum(icat.get("opt_lex_optimal_pct")) and isnum(cas.get("opt_lex_optimal_pct"))):
            return
        oi, ob = num(icat, "opt_lex_optimal_pct"), num(cas, "opt_lex_optimal_pct")
        text = (
            f"**Optimality** (exact lexicographic optimum of each step's hierarchy): "
            f"the cascade is optimal at {ob:.1f} % of sampled steps, iCAT at {oi:.1f} %"
        )
        if icat.get("opt_first_level"):
            g = num(icat, "opt_first_gap_mean")
            text += (
                f"; iCAT's first non-optimal level is most often "
                f"{level_name(self.sc, icat['opt_first_level'])}, mean gap "
                f"{g:.1e} (≈ {math.sqrt(max(g, 0)):.1e} rate residual)"
            )
        if cas.get("opt_first_level"):
            text += (
                "; the cascade's first non-optimal level is "
                f"{level_name(self.sc, cas['opt_first_level'])}"
            )
        self.out.append(text + ".")
        s = better(oi, ob, False, OPTIMALITY)
        if s:
            self.win(s, "optimality")

    def continuity(self) -> None:
        for key, where in (
            ("jump_transition_max", "across transitions"),
            ("jump_steady_max", "outside transitions"),
        ):
            ji, jb = num(self.icat, key), num(self.cas, key)
            s = better(ji, jb, True, CONTINUITY)
            if s is None:
                continue
            if s == 0:
                self.out.append(f"**Continuity {where}**: equal (max ‖Δẏ‖∞ {ji:.3g}).")
                continue
            w = self.win(s, f"continuity {where}")
            loser = self.icat if w == self.cascade else self.cas
            at = num(loser, "jump_max_at_s")
            when = (
                f"; the other's largest jump is at t = {at:.2f} s"
                if finite(at) and loser.get("jump_max") == max(ji, jb)
                else ""
            )
            self.out.append(
                f"**Continuity {where}**: {w} is smoother, max ‖Δẏ‖∞ {min(ji, jb):.3g} vs "
                f"{max(ji, jb):.3g} ({max(ji, jb) / max(min(ji, jb), 1e-12):.1f}× smaller){when}."
            )

    def speed(self) -> None:
        icat, cas = self.icat, self.cas
        ti, tb = num(icat, "step_median_us"), num(cas, "step_median_us")
        s = better(ti, tb, True, SPEED)
        if s is None:
            return
        if s == 0:
            self.out.append(f"**Speed**: equal ({ti:.0f} µs median per step).")
            return
        w = self.win(s, "speed")
        ratio = max(ti, tb) / max(min(ti, tb), 1e-9)
        self.out.append(
            f"**Speed**: {w} is {ratio:.1f}× faster per control step (median "
            f"{min(ti, tb):.0f} vs {max(ti, tb):.0f} µs; solve alone: iCAT "
            f"{icat['solve_median_us']:.0f}, cascade {cas['solve_median_us']:.0f} µs)."
        )

    def backends(self) -> None:
        rows = self.rows
        backends = [r for r in rows if r["method"] == "cascade" and not r["error"]]
        if not (len(backends) > 1 or (backends and len(backends) < len(rows) - 1)):
            return
        passing = [r["solver"] for r in backends if r.get("success")]
        fastest = min(backends, key=lambda r: r["step_median_us"])
        slowest = max(backends, key=lambda r: r["step_median_us"])
        tt = [t for t in (num(r, "time_to_complete_s") for r in backends) if finite(t)]
        spread = f"; mission times span {max(tt) - min(tt):.3f} s" if len(tt) > 1 else ""
        if self.errored_cascades():
            spread += "; failed to run: " + self.errored_cascades()
        inexact = [
            f"`{r['solver']}` ({r['opt_lex_optimal_pct']:.1f} %, first at "
            f"{level_name(self.sc, r.get('opt_first_level'))}, max gap "
            f"{r.get('opt_first_gap_max', math.nan):.1e})"
            for r in backends
            if isnum(r.get("opt_lex_optimal_pct"))
            and r["opt_lex_optimal_pct"] < EXACT_PCT
            and r.get("opt_first_level")
        ]
        exact = (
            "; not lexicographically optimal at every sampled step: " + ", ".join(inexact)
            if inexact
            else "; all lexicographically optimal at every sampled step"
        )
        self.out.append(
            f"**Cascade backends**: {len(passing)}/{len(backends)} pass; fastest "
            f"`{fastest['solver']}` ({fastest['step_median_us']:.0f} µs), slowest "
            f"`{slowest['solver']}` ({slowest['step_median_us']:.0f} µs){spread}{exact}."
        )

    def headline(self) -> str:
        summary = [
            f"{w} on {', '.join(self.wins[w])}" for w in (self.cascade, ICAT) if self.wins[w]
        ]
        return (
            "**Verdict**: better — " + ("; ".join(summary) if summary else "neither (a tie)") + "."
        )


def _failures(judge: _Judge) -> list[str]:
    icat, cas = judge.icat, judge.cas
    out = [
        f"**`{r['solver']}` failed** at t = {r.get('failed_at_s', math.nan):.3f} s: {r['error']}"
        for r in (icat, cas)
        if r.get("error")
    ]
    if icat.get("error") and cas.get("error"):
        out.insert(0, "**Verdict**: both methods failed to run.")
    else:
        winner = ICAT if cas.get("error") else judge.cascade
        out.insert(0, f"**Verdict**: better — {winner} (the other method failed to run).")
    if judge.errored_cascades():
        out.append(f"**Cascade backends that failed**: {judge.errored_cascades()}.")
    return out


def verdict(sc, icat: dict | None, cas: dict | None, all_rows: list[dict]) -> list[str]:
    """Bullets: which method did better, on what, by how much (iCAT vs the best cascade)."""
    if icat is None or cas is None:
        return ["Only one method ran on this exercise; see the table."]
    judge = _Judge(sc, icat, cas, all_rows)
    if icat.get("error") or cas.get("error"):
        return _failures(judge)
    for aspect in (judge.success, judge.mission_time, judge.safety, judge.optimality,
                   judge.continuity, judge.speed, judge.backends):  # fmt: skip
        aspect()
    return [judge.headline(), *judge.out]
