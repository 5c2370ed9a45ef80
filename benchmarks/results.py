"""The stored results of a benchmark: what they hold, how they are written and read back.

A benchmark folder holds

* ``results.csv`` — one tidy row per (scenario, solver), columns :data:`COLUMNS` (then the
  per-scenario ones of :data:`DYNAMIC`), with ``results.schema.json`` next to it giving each
  column's unit and meaning; NaN is written ``nan``, a missing value is an empty cell;
* ``optimality.csv`` — one row per (scenario, solver, level), columns :data:`LEVEL_SCHEMA`, with
  ``optimality.schema.json`` next to it;
* ``step_times.parquet`` — every step's ``step_time`` and ``solve_time`` (s) per run;
* ``summary.json`` — configuration, machine, time breakdown, DAQP yardstick, scenario files.

:func:`write` writes them from a :class:`BenchResult`; :func:`load` reads them back into one,
which is what :func:`benchmarks.report.render_report` renders.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .solvers import BenchError

#: ``results.csv``'s fixed columns: (name, unit, meaning). Units: "" for labels and flags.
COLUMNS: list[tuple[str, str, str]] = [
    ("scenario", "", "exercise name"),
    ("solver", "", "solver with its backend (icat, cascade:<backend>, cascade-exact:<backend>)"),
    ("method", "", "icat or cascade"),
    ("backend", "", "QP backend of the cascade (empty for iCAT)"),
    ("mode", "", "quick (shortened horizon) or full"),
    ("horizon_s", "s", "simulated horizon asked for"),
    ("error", "", "the exception that stopped the run (empty: ran to the end)"),
    ("failed_at_s", "s", "mission time of the step that raised"),
    ("judged", "", "the horizon allows a verdict on the criteria (false: shortened run)"),
    ("success", "", "every criterion passed and the run was not stopped (empty: not judged)"),
    ("stopped", "", "why the simulator ended the run early: its state was no longer finite"),
    ("criteria_passed", "", "passed/total criteria"),
    ("steps", "1", "control steps run"),
    ("simulated_s", "s", "simulated time"),
    ("actions_completed", "1", "actions whose trigger held"),
    ("mission_complete", "", "every action completed"),
    ("time_to_complete_s", "s", "mission time at which the last action completed"),
    ("min_clearance", "m", "smallest true clearance over the run"),
    ("clearance_margin", "m", "smallest clearance − h_min once h_min was reached"),
    ("joint_margin", "rad", "smallest distance of a joint to its limit"),
    ("max_tilt", "rad", "largest vehicle tilt"),
    ("jump_max", "mixed (m/s, rad/s)", "largest ‖ẏ(t+dt) − ẏ(t)‖∞"),
    ("jump_max_at_s", "s", "time of that largest jump"),
    ("jump_transition_max", "mixed (m/s, rad/s)", "largest jump ending inside a transition"),
    ("jump_steady_max", "mixed (m/s, rad/s)", "largest jump outside transitions"),
    ("peak_linear", "m/s", "largest ‖v‖ of the vehicle command"),
    ("peak_angular", "rad/s", "largest ‖ω‖ of the vehicle command"),
    ("peak_joint", "rad/s", "largest |q̇ᵢ|"),
    ("step_median_us", "µs", "median step time (kinematics + task assembly + solve)"),
    ("step_p95_us", "µs", "95th percentile of the step time"),
    ("step_max_us", "µs", "largest step time"),
    ("solve_median_us", "µs", "median time of the solver calls of a step"),
    ("solve_p95_us", "µs", "95th percentile of the solve time"),
    ("solve_max_us", "µs", "largest solve time"),
    ("kinematics_median_us", "µs", "median kinematics time"),
    ("task_median_us", "µs", "median task evaluation and level assembly time"),
    ("warmup_build_s", "s", "building the solver before the warm-up run (imports)"),
    ("warmup_first_solve_s", "s", "first solve of the warm-up run (JIT compile or cache load)"),
    ("warmup_s", "s", "whole discarded warm-up run (model, solver, first steps)"),
    ("daqp_stacks", "1", "stacks sampled from the run and timed against DAQP hierarchical"),
    ("daqp_solve_median_us", "µs", "median solve time of the solver on those stacks"),
    ("daqp_solve_p95_us", "µs", "95th percentile of the solver's time on those stacks"),
    ("daqp_median_us", "µs", "median time of DAQP's hierarchical mode on the same stacks"),
    ("daqp_p95_us", "µs", "95th percentile of DAQP hierarchical on the same stacks"),
    ("daqp_ratio", "1", "solver ÷ DAQP hierarchical, ratio of the two medians"),
    ("daqp_not_optimal", "1", "stacks where DAQP's exit flag was not optimal"),
    ("qp_calls_mean", "1", "backend QPs per step, mean"),
    ("fallbacks", "1", "levels answered by a solver fallback, whole run"),
    ("hierarchy_rows", "1", "task rows of the largest defining hierarchy"),
    ("hierarchy_levels", "1", "levels of the largest defining hierarchy"),
    ("opt_reference", "", "the optimality reference (then its fallback)"),
    ("opt_every", "1", "optimality sampled every k-th step"),
    ("opt_sampled", "1", "steps compared with the reference"),
    ("opt_skipped_transition", "1", "sampled steps skipped inside transitions"),
    ("opt_ref_failures", "1", "steps the reference failed to solve"),
    ("opt_ref_fallback", "1", "steps judged against the fallback reference"),
    ("opt_lex_optimal_pct", "%", "sampled steps not lexicographically worse than the reference"),
    ("opt_exact_pct", "%", "sampled steps without any meaningful gap"),
    ("opt_traded", "1", "steps trading a sub-tolerance loss for a gain below"),
    ("opt_first_level", "", "first non-optimal level, most often (unified level index)"),
    ("opt_first_gap_mean", "(task rate)²", "gap at that level, mean"),
    ("opt_first_gap_max", "(task rate)²", "gap at that level, max"),
    ("opt_ref_worse", "1", "steps beating every reference (should be 0)"),
    ("wall_s", "s", "wall time of the timed run"),
]
BASE_COLUMNS = [name for name, _, _ in COLUMNS]
#: Per-scenario columns, by prefix: (prefix, unit, meaning).
DYNAMIC: list[tuple[str, str, str]] = [
    ("crit_", "criterion's", "value of the criterion (scenario file)"),
    ("pass_", "", "whether the criterion passed (empty: not judged)"),
    ("reached_", "s", "mission time the criterion's value was first reached"),
    ("t_done_", "s", "time the action completed (NaN: never)"),
    ("final_value_", "task's", "the task's value at the last step its action was current"),
    ("gap_", "(task rate)²", "per-level optimality gap, mean and max (L<k>, norm)"),
]
DYNAMIC_PREFIXES = tuple(prefix for prefix, _, _ in DYNAMIC)
#: ``optimality.csv``'s columns: (name, unit, meaning); gaps in squared task-rate units.
LEVEL_SCHEMA: list[tuple[str, str, str]] = [
    ("scenario", "", "exercise name"),
    ("solver", "", "solver with its backend"),
    ("level", "", "L<k> (unified hierarchy level) or norm (minimum-norm level)"),
    ("tasks", "", "the level's tasks"),
    ("n", "1", "sampled steps holding the level"),
    ("mean", "(task rate)²", "mean gap ‖w_k(ẏ)‖² − ‖w_k(ẏ*)‖²"),
    ("max", "(task rate)²", "largest gap"),
    ("min", "(task rate)²", "smallest gap"),
    ("meaningful", "1", "steps with a meaningful gap at this level"),
    ("first", "1", "steps where this level had the first meaningful gap"),
    ("residual_mean", "(task rate)²", "mean ‖w_k‖² of the solver"),
    ("ref_residual_mean", "(task rate)²", "mean ‖w_k‖² of the reference"),
]
LEVEL_COLUMNS = [name for name, _, _ in LEVEL_SCHEMA]
#: Measured-time columns that are not in µs: they differ run to run, as the ``*_us`` ones.
TIMED_COLUMNS = ("wall_s", "warmup_build_s", "warmup_first_solve_s", "warmup_s", "daqp_ratio")


def is_timing(column: str) -> bool:
    """A column holding a measured time (or a ratio of two), which differs run to run."""
    return column.endswith("_us") or column in TIMED_COLUMNS


#: Columns whose empty cell is the empty string, not a missing value.
TEXT_COLUMNS = ("error", "backend", "opt_first_level", "opt_reference")


@dataclass
class Record:
    """One (scenario, solver) run: its tidy row, per-level gaps and per-step times."""

    scenario: str
    solver: str
    row: dict
    per_level: list[dict] = field(default_factory=list)
    step_time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    solve_time: np.ndarray = field(default_factory=lambda: np.zeros(0))


@dataclass
class BenchResult:
    out: Path
    command: str
    quick: bool
    scenarios: list  # Scenario objects, in run order
    solvers: list[str]
    skipped_backends: dict[str, str]
    skipped_scenarios: dict[str, str]
    records: list[Record]
    machine_start: dict
    load_end: str
    opt_every: int
    largest: dict = field(default_factory=dict)
    breakdown: dict = field(default_factory=dict)
    daqp: dict = field(default_factory=dict)
    agreement: dict = field(default_factory=dict)
    comparison_figures: dict = field(default_factory=dict)
    wall_s: float = 0.0
    executor: str = ""  # how the runs were executed (serial, processes, Dask)
    resumed: int = 0  # pairs taken from the store instead of run (--resume)

    @property
    def rows(self) -> list[dict]:
        return [r.row for r in self.records]


# -- results.csv ----------------------------------------------------------------------------------
def result_columns(rows: list[dict]) -> list[str]:
    keys = {k for row in rows for k in row}
    columns = [c for c in BASE_COLUMNS if c in keys or c in ("scenario", "solver", "error")]
    for prefix in DYNAMIC_PREFIXES:
        columns += sorted(
            (k for k in keys if k.startswith(prefix) and k not in columns), key=_column_order
        )
    columns += sorted(keys - set(columns))
    return columns


def _column_order(key: str):
    """Group ``gap_<level>_mean/max`` by level (``norm`` last), mean before max."""
    if key.startswith("gap_"):
        level, _, stat = key[4:].rpartition("_")
        number = 10**6 if level == "norm" else int(level.removeprefix("L"))
        return (number, level, stat != "mean")
    return (0, key, False)


def column_schema(columns: list[str]) -> list[dict]:
    """Unit and meaning of each of ``columns`` (the ``results.schema.json`` sidecar)."""
    fixed = {name: (unit, text) for name, unit, text in COLUMNS}
    out = []
    for name in columns:
        unit, text = fixed.get(name, ("", ""))
        for prefix, p_unit, p_text in DYNAMIC:
            if name not in fixed and name.startswith(prefix):
                unit, text = p_unit, p_text
        out.append({"name": name, "unit": unit, "description": text})
    return out


def _cell(value):
    if isinstance(value, bool | np.bool_) or value is None:
        return "" if value is None else str(bool(value)).lower()
    if isinstance(value, float | np.floating):
        return "nan" if math.isnan(value) else f"{float(value):.9g}"
    return value


def _parse(text: str):
    if text in ("true", "false"):
        return text == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def write_csv(path: Path, rows: list[dict], columns: list[str]) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns, restval="", extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _cell(v) for k, v in row.items()})


def read_csv(path: Path) -> list[dict]:
    """Rows of a CSV written by :func:`write_csv`, typed back (empty cell: key left out)."""
    with open(path, newline="") as f:
        return [
            {k: _parse(v) for k, v in row.items() if v != "" or k in TEXT_COLUMNS}
            for row in csv.DictReader(f)
        ]


# -- step times ------------------------------------------------------------------------------------
def write_step_times(path: Path, records: list[Record]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    n = [r.step_time.size for r in records]
    table = pa.table(
        {
            "scenario": pa.array(np.repeat([r.scenario for r in records], n)).dictionary_encode(),
            "solver": pa.array(np.repeat([r.solver for r in records], n)).dictionary_encode(),
            "step_time": np.concatenate([r.step_time for r in records] or [np.zeros(0)]),
            "solve_time": np.concatenate([r.solve_time for r in records] or [np.zeros(0)]),
        }
    )
    pq.write_table(table, path, compression="zstd")


def read_step_times(path: Path) -> dict[tuple[str, str], tuple[np.ndarray, np.ndarray]]:
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    scen = np.asarray(table.column("scenario").to_pylist(), dtype=object)
    solv = np.asarray(table.column("solver").to_pylist(), dtype=object)
    step = table.column("step_time").to_numpy()
    solve = table.column("solve_time").to_numpy()
    out = {}
    for key in dict.fromkeys(zip(scen, solv, strict=True)):
        mask = (scen == key[0]) & (solv == key[1])
        out[(str(key[0]), str(key[1]))] = (step[mask], solve[mask])
    return out


# -- the whole folder ------------------------------------------------------------------------------
def summary(result: BenchResult) -> dict:
    """``summary.json``: everything of the run that is not a table."""
    return {
        "command": result.command,
        "mode": "quick" if result.quick else "full",
        "wall_s": result.wall_s,
        "solvers": result.solvers,
        "skipped_backends": result.skipped_backends,
        "skipped_scenarios": result.skipped_scenarios,
        "scenarios": [sc.name for sc in result.scenarios],
        "scenario_files": {sc.name: str(sc.path) for sc in result.scenarios},
        "opt_every": result.opt_every,
        "executor": result.executor,
        "machine": result.machine_start,
        "load_average_end": result.load_end,
        "largest": result.largest,
        "breakdown": result.breakdown,
        "daqp_hierarchical": result.daqp,
        "reference_agreement": result.agreement,
        "comparison_figures": {
            name: _relative(path, result.out) for name, path in result.comparison_figures.items()
        },
    }


def _relative(path, out: Path) -> str:
    try:
        return str(Path(path).relative_to(out))
    except ValueError:
        return str(path)


def write(result: BenchResult) -> None:
    """Write the stored results of ``result`` into ``result.out`` (see the module docstring)."""
    out = result.out
    rows = result.rows
    columns = result_columns(rows)
    write_csv(out / "results.csv", rows, columns)
    schema = {"file": "results.csv", "columns": column_schema(columns)}
    (out / "results.schema.json").write_text(json.dumps(schema, indent=1, ensure_ascii=False))
    per_level = [p for r in result.records for p in r.per_level]
    write_csv(out / "optimality.csv", per_level, LEVEL_COLUMNS)
    levels = [{"name": n, "unit": u, "description": d} for n, u, d in LEVEL_SCHEMA]
    text = json.dumps({"file": "optimality.csv", "columns": levels}, indent=1, ensure_ascii=False)
    (out / "optimality.schema.json").write_text(text)
    write_step_times(out / "step_times.parquet", result.records)
    text = json.dumps(summary(result), indent=2, default=_json_default)
    (out / "summary.json").write_text(text)


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    return str(value)


def _scenarios(out: Path, names: list[str], files: dict[str, str]) -> list:
    from hqp.scenarios import spec

    loaded = []
    for name in names:
        path = Path(files.get(name, name))
        try:
            loaded.append(spec.load(path if path.exists() else name))
        except spec.ScenarioError as exc:
            raise BenchError(
                f"{out}: scenario {name!r} of summary.json does not load: {exc}"
            ) from exc
    return loaded


def _breakdown(stored: dict) -> dict:
    """JSON turned the level keys into strings; make them the unified level numbers again."""
    for m in stored.get("methods", {}).values():
        for key in ("level_us", "active_rows", "status"):
            if key in m:
                m[key] = {int(k): v for k, v in m[key].items()}
    return stored


def load(out) -> BenchResult:
    """Read a benchmark folder written by :func:`write` back into a :class:`BenchResult`."""
    out = Path(out)
    needed = [out / n for n in ("results.csv", "optimality.csv", "summary.json")]
    missing = [p.name for p in needed if not p.is_file()]
    if missing:
        raise BenchError(f"{out}: not a benchmark folder (missing {', '.join(missing)})")
    info = json.loads((out / "summary.json").read_text())
    times = (
        read_step_times(out / "step_times.parquet") if (out / "step_times.parquet").exists() else {}
    )
    levels = read_csv(out / "optimality.csv")
    records = []
    for row in read_csv(out / "results.csv"):
        key = (str(row["scenario"]), str(row["solver"]))
        step, solve = times.get(key, (np.zeros(0), np.zeros(0)))
        mine = [p for p in levels if (str(p["scenario"]), str(p["solver"])) == key]
        records.append(Record(key[0], key[1], row, mine, step, solve))
    return BenchResult(
        out=out,
        command=info["command"],
        quick=info["mode"] == "quick",
        scenarios=_scenarios(out, info["scenarios"], info.get("scenario_files", {})),
        solvers=list(info["solvers"]),
        skipped_backends=info.get("skipped_backends", {}),
        skipped_scenarios=info.get("skipped_scenarios", {}),
        records=records,
        machine_start=info["machine"],
        load_end=info.get("load_average_end", ""),
        opt_every=int(info["opt_every"]),
        largest=info.get("largest", {}),
        breakdown=_breakdown(info.get("breakdown", {})),
        daqp=info.get("daqp_hierarchical", {}),
        agreement=info.get("reference_agreement", {}),
        comparison_figures={k: out / v for k, v in info.get("comparison_figures", {}).items()},
        wall_s=float(info.get("wall_s", 0.0)),
        executor=info.get("executor", ""),
    )
