"""How ``hqp bench`` executes its pairs: resume checks, submission, storage, figures.

:func:`execute` runs every (scenario, solver) :class:`PairTask` not already stored on the chosen
executor (:mod:`benchmarks.parallel`), stores each outcome the moment it arrives
(:mod:`benchmarks.store`), and draws a scenario's comparison figure (iCAT beside the best
cascade backend) once its last solver is done; trajectories no figure shows are then dropped
from the store. :func:`stored_runs` checks that what ``--resume`` would reuse was made with the
same settings.
"""

from __future__ import annotations

import sys
import time
from functools import partial
from pathlib import Path

from . import parallel, solvers, store
from .pairs import PairOutcome, PairTask, run_pair
from .progress import progress_bar
from .results import Record
from .stats import best_cascade


def settings(quick, every, n_stacks, tasks, stack_source, n_daqp: int = 0) -> dict:
    """What a stored pair's numbers depend on (checked by ``--resume``) and what a report
    rebuild needs to find the scenarios again."""
    return {
        "kind": "bench",
        "quick": quick,
        "opt_every": every,
        "n_stacks": n_stacks,
        "stack_source": stack_source,
        "n_daqp": n_daqp,
        "horizons": {t.scenario.name: t.horizon for t in tasks},
        "scenarios": {t.scenario.name: str(t.scenario.path) for t in tasks},
        "solvers": list(dict.fromkeys(t.solver for t in tasks)),
    }


def stored_runs(out, settings: dict, tasks: list[PairTask]) -> dict:
    """The stored outcomes of ``tasks`` (without trajectories), after checking the settings."""
    old = store.read_manifest(out)
    if old is None:
        return {}
    for key in ("kind", "quick", "opt_every", "n_stacks", "stack_source", "n_daqp"):
        was = old.get(key, 0) if key == "n_daqp" else old.get(key)  # older runs timed none
        if was != settings[key]:
            raise solvers.BenchError(
                f"--resume: {out} holds runs made with {key} = {was!r}, this run has "
                f"{settings[key]!r}; use the same options or another --out"
            )
    old_h = old.get("horizons", {})
    for name, h in settings["horizons"].items():
        if name in old_h and old_h[name] != h:
            raise solvers.BenchError(
                f"--resume: {out} holds {name} runs of horizon {old_h[name]} s, this run asks "
                f"{h} s; use the same --quick/--duration or another --out"
            )
    found = {}
    for t in tasks:
        outcome = store.load(out, t.scenario.name, t.solver, trajectory=False)
        if outcome is not None:
            found[(t.scenario.name, t.solver)] = outcome
    return found


def execute(result, tasks, stored, executor, plots, progress, log, start) -> dict:
    """Run the pairs not in ``stored``; store each as it finishes; draw each scenario's figure
    when its last solver finishes. Returns every outcome by (scenario, solver)."""
    outcomes = dict(stored)
    todo = [t for t in tasks if (t.scenario.name, t.solver) not in stored]
    if not executor.in_process:  # longest first: the last runs to finish are the short ones
        todo.sort(key=lambda t: -t.n_steps)
    per_scenario = {sc.name: len(result.solvers) for sc in result.scenarios}
    remaining = dict(per_scenario)
    for key in stored:
        remaining[key[0]] -= 1
    bar = progress_bar(sum(t.n_steps for t in tasks), progress, "hqp bench", "step", log)
    bar.update(sum(t.n_steps for t in tasks if (t.scenario.name, t.solver) in stored))

    def finished(i: int, outcome: PairOutcome) -> None:
        task, rec = todo[i], outcome.record
        store.save(result.out, outcome)
        outcome.trajectory = None  # on disk now; figures read it back
        outcomes[(rec.scenario, rec.solver)] = outcome
        if not executor.in_process:
            bar.update(task.n_steps)
        bar.set_postfix_str(f"{rec.scenario} · {rec.solver}", refresh=False)
        if getattr(bar, "lines", False):
            success = rec.row.get("success")  # None: a shortened horizon, no verdict
            verdict = {True: "pass", False: "fail"}[success] if isinstance(success, bool) else ""
            status = rec.row["error"] or verdict or "not judged"
            print(
                f"[{len(outcomes)}/{len(tasks)}] {rec.scenario} · {rec.solver}: {status} "
                f"({rec.row['wall_s']:.1f} s, {time.perf_counter() - start:.0f} s total)",
                file=sys.stderr,
                flush=True,
            )
        remaining[rec.scenario] -= 1
        if remaining[rec.scenario] == 0:
            scenario_done(result, task.scenario, outcomes, plots)

    for sc in result.scenarios:  # scenarios finished entirely before a resume
        if remaining[sc.name] == 0:
            scenario_done(result, sc, outcomes, plots)
    fn = partial(run_pair, tick=bar.update) if executor.in_process else run_pair
    try:
        parallel.run_ordered(executor, fn, todo, finished)
    finally:
        bar.close()
        executor.close()
    return outcomes


def scenario_done(result, sc, outcomes, plots) -> None:
    """Draw the scenario's comparison figure; drop the stored trajectories it does not use."""
    records = [outcomes[(sc.name, s)].record for s in result.solvers]
    path, used = comparison_figure(result.out, sc, records, plots)
    if path is not None:
        result.comparison_figures[sc.name] = path
    for name in result.solvers:
        if name not in used:
            store.drop_trajectory(result.out, sc.name, name)


def largest_stacks(result, tasks, outcomes, stack_source) -> list:
    """Pick the largest hierarchy of the ``stack_source`` runs (first in run order on ties);
    set ``result.largest`` and return its sampled stacks."""
    largest = {"rows": -1, "levels": -1}
    stacks: list = []
    for t in tasks:
        outcome = outcomes[(t.scenario.name, t.solver)]
        row = outcome.record.row
        if t.solver != stack_source or row.get("error") or "hierarchy_rows" not in row:
            continue
        size = (row["hierarchy_rows"], row["hierarchy_levels"])
        if size > (largest["rows"], largest["levels"]):
            largest = {"scenario": t.scenario.name, "rows": size[0], "levels": size[1],
                       "source": t.solver}  # fmt: skip
            stacks = outcome.stacks
    result.largest = largest
    return stacks


def figure_pair(records: list[Record], scenario: str) -> list[str]:
    """The solvers of ``scenario``'s comparison figure: iCAT and the best cascade (else the
    first two that ran)."""
    ran = [r.solver for r in records if r.scenario == scenario and not r.row["error"]]
    pair = [s for s in ("icat", best_cascade(records, scenario)) if s in ran]
    return pair or ran[:2]


def comparison_figure(out, sc, records: list[Record], plots: bool = True):
    """Draw ``figures/compare_<scenario>.png`` from the stored trajectories; return the path
    (None when not drawn) and the solvers it shows."""
    used = figure_pair(records, sc.name)
    if not plots or not used:
        return None, used
    from hqp.scenarios.plots import plot_comparison, slug

    trajs = {}
    for name in used:
        outcome = store.load(out, sc.name, name, trajectory=True)
        if outcome is not None and outcome.trajectory is not None:
            trajs[name] = outcome.trajectory
    path = Path(out) / "figures" / f"compare_{slug(sc.name)}.png"
    try:
        return plot_comparison(trajs, sc, path), used
    except Exception as exc:  # a figure must never cost the numbers
        print(f"hqp bench: figure for {sc.name} failed: {exc}", file=sys.stderr)
        return None, used
