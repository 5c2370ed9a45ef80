"""Run outputs: the trajectory (CSV or Parquet, with its schema) and ``summary.json``.

A trajectory is written as

* ``trajectory.csv`` — one row per control step, the columns of :mod:`.schema` with the
  ``action`` column as the action's *name*, next to ``trajectory.schema.json``: every column's
  unit, kind and meaning, and the run facts the tools need to read it back (action names, task
  types and parameters, action end times, transition time);
* or ``trajectory.parquet`` — the same table, columnar and zstd-compressed, float64 exact (for
  long runs: 2.4× smaller than the CSV on a 4000-step q1 run, and faster to write and read),
  the action a dictionary-encoded string column, the schema and run facts in the file's own
  metadata.

:func:`read_trajectory` reads either back into a :class:`Trajectory` that the criteria, the
benchmark metrics and the plots take as they take a fresh run.
"""

from __future__ import annotations

import json
import platform
from pathlib import Path

import numpy as np

import hqp

from . import judge, schema
from .simulator import Trajectory
from .solvers import parse

FORMATS = ("csv", "parquet")
SCHEMA_SUFFIX = ".schema.json"
#: Significant digits of the CSV cells (the simulation's own state is float64).
CSV_DIGITS = 10
_META_KEY = b"hqp.trajectory"


def trajectory_path(out_dir, fmt: str = "csv") -> Path:
    if fmt not in FORMATS:
        raise hqp.ConfigurationError(f"unknown trajectory format {fmt!r}; use one of {FORMATS}")
    return Path(out_dir) / f"trajectory.{fmt}"


def _run_facts(traj: Trajectory) -> dict:
    return {
        "columns": schema.to_dicts(traj.column_schema()),
        "action_names": list(traj.action_names),
        "task_kinds": dict(traj.task_kinds),
        "task_params": {n: _jsonable(p) for n, p in traj.task_params.items()},
        "completed_at": [float(t) for t in traj.completed_at],
        "complete": bool(traj.complete),
        "stopped": traj.stopped,
        "transition_time": float(traj.transition_time),
    }


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, str | int | float | bool) or value is None:
        return value
    return None  # derived objects (e.g. cached frames) are rebuilt from the parameters


def _action_labels(traj: Trajectory) -> np.ndarray:
    names = np.asarray(traj.action_names + [""], dtype=object)
    index = np.nan_to_num(traj.columns[schema.ACTION], nan=-1).astype(int)
    return names[index]  # -1 (never logged) -> ""


def write_trajectory(traj: Trajectory, path) -> Path:
    """Write ``traj`` to ``path`` (``.csv`` with its schema sidecar, or ``.parquet``)."""
    path = Path(path)
    if path.suffix == ".parquet":
        _write_parquet(traj, path)
        return path
    names = traj.column_names()
    cells = [
        _action_labels(traj)
        if n == schema.ACTION
        else np.char.mod(f"%.{CSV_DIGITS}g", traj.columns[n])
        for n in names
    ]
    lines = [",".join(names)]
    lines += [",".join(row) for row in zip(*cells, strict=True)]
    path.write_text("\n".join(lines) + "\n")
    sidecar = path.with_name(path.stem + SCHEMA_SUFFIX)
    sidecar.write_text(json.dumps(_run_facts(traj), indent=1))
    return path


def write_trajectory_csv(traj: Trajectory, path) -> None:
    """``trajectory.csv`` and its schema sidecar (see :func:`write_trajectory`)."""
    write_trajectory(traj, Path(path).with_suffix(".csv"))


def _write_parquet(traj: Trajectory, path: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    arrays = {}
    for name in traj.column_names():
        if name == schema.ACTION:
            arrays[name] = pa.array(_action_labels(traj).astype(str)).dictionary_encode()
        else:
            arrays[name] = pa.array(np.asarray(traj.columns[name], dtype=float))
    table = pa.table(arrays)
    meta = {_META_KEY: json.dumps(_run_facts(traj)).encode()}
    pq.write_table(table.replace_schema_metadata(meta), path, compression="zstd")


def read_trajectory(path) -> Trajectory:
    """A written trajectory (file, or run folder holding one) as a :class:`Trajectory`."""
    path = Path(path)
    if path.is_dir():
        found = [trajectory_path(path, f) for f in FORMATS if trajectory_path(path, f).exists()]
        if not found:
            raise hqp.ConfigurationError(f"{path}: no trajectory.csv or trajectory.parquet")
        path = found[0]
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq

        table = pq.read_table(path)
        facts = json.loads(table.schema.metadata[_META_KEY])
        raw = {n: table.column(n).to_numpy() for n in table.column_names}
        raw[schema.ACTION] = np.asarray(table.column(schema.ACTION).to_pylist(), dtype=object)
    else:
        sidecar = path.with_name(path.stem + SCHEMA_SUFFIX)
        if not sidecar.is_file():
            raise hqp.ConfigurationError(f"{path}: no {sidecar.name} next to it (written with it)")
        facts = json.loads(sidecar.read_text())
        raw = _read_csv(path)
    expected = schema.names(schema.from_dicts(facts["columns"]))
    if list(raw) != expected:
        missing = sorted(set(expected) - set(raw)) or sorted(set(raw) - set(expected))
        raise hqp.ConfigurationError(f"{path}: columns differ from its schema ({missing[:5]})")
    return _trajectory(raw, facts)


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    header, *rows = path.read_text().splitlines()
    names = header.split(",")
    cells = np.array([r.split(",") for r in rows], dtype=object).reshape(len(rows), len(names))
    return {n: cells[:, k] for k, n in enumerate(names)}


def _trajectory(raw: dict[str, np.ndarray], facts: dict) -> Trajectory:
    actions = list(facts["action_names"])
    lookup = {name: float(k) for k, name in enumerate(actions)}
    columns = {}
    for name, values in raw.items():
        if name == schema.ACTION:
            columns[name] = np.array([lookup.get(str(v), np.nan) for v in values], dtype=float)
        else:
            columns[name] = np.asarray(values, dtype=float)
    return Trajectory(
        columns=columns,
        action_names=actions,
        task_params=facts["task_params"],
        completed_at=list(facts["completed_at"]),
        complete=bool(facts["complete"]),
        transition_time=float(facts["transition_time"]),
        stopped=str(facts.get("stopped", "")),
        task_kinds=dict(facts["task_kinds"]),
    )


def summarize(scenario, solver: str, traj: Trajectory, wall_time: float) -> dict:
    """``summary.json``: outcome, criteria, timing and the solver with its backend. Criteria are
    judged as :func:`judge.evaluate_all` judges them (comparisons run their baseline mission);
    a run on a shortened horizon is not judged (``judged`` false)."""
    criteria = judge.evaluate_all(scenario, traj, solver)
    step = traj.columns["step_time"]
    solve = traj.columns["solve_time"]
    name = parse(solver)
    return {
        "scenario": scenario.name,
        "title": scenario.title,
        "scenario_file": str(scenario.path.resolve()),  # for `hqp replay`
        "solver": name.label,
        "method": name.method,
        "backend": name.backend or "",
        "damping": name.damping,
        "passed": judge.succeeded(traj, criteria),
        "stopped": traj.stopped,
        "judged": judge.judged(traj, scenario.duration, scenario.dt),
        "criteria": criteria,
        "steps": int(step.size),
        "simulated_time": float(traj.columns["t"][-1] + scenario.dt) if step.size else 0.0,
        "actions_completed": len(traj.completed_at),
        "action_end_times": list(traj.completed_at),
        "mission_complete": traj.complete,
        "wall_time_s": wall_time,
        "step_time_us": _percentiles(step),
        "solve_time_us": _percentiles(solve),
        "versions": {"hqp": hqp.__version__, "python": platform.python_version()},
    }


def _percentiles(x: np.ndarray) -> dict:
    if x.size == 0:
        return {}
    return {
        "median": float(np.median(x) * 1e6),
        "p95": float(np.percentile(x, 95) * 1e6),
        "max": float(np.max(x) * 1e6),
    }
