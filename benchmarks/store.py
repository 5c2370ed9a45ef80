"""Stored benchmark runs: each finished (scenario, solver) pair on disk, as soon as it finishes.

``OUT/runs/`` holds, per pair, ``<scenario>__<solver>.json`` (the tidy row and the per-level
optimality rows, JSON with ``NaN`` for missing numbers: Python floats round-trip exactly),
``.npz`` (the per-step times, and the logged trajectory columns while a figure may need them)
and, for the solver whose hierarchies feed the time breakdown, ``.stacks.pkl`` (the sampled
stacks: lists of :mod:`hqp` task objects). ``manifest.json`` records the settings the runs were
made with, so that ``--resume`` continues only a benchmark of the same settings.

Every file is written to a temporary name and renamed (atomic on POSIX), the JSON last: a pair
counts as finished only when its JSON exists, so an interrupted write is simply re-run.
"""

from __future__ import annotations

import json
import os
import pickle
import shutil
from pathlib import Path

import numpy as np

from .metrics import slug
from .pairs import PairOutcome, Record
from .solvers import BenchError

STORE_DIR = "runs"
MANIFEST = "manifest.json"
#: Format of the stored files; bump when they change incompatibly.
STORE_VERSION = 1
#: Trajectory fields kept beside the columns (what figures and criteria read).
TRAJECTORY_META = (
    "action_names",
    "task_params",
    "completed_at",
    "complete",
    "transition_time",
    "stopped",
)


def root(out) -> Path:
    return Path(out) / STORE_DIR


def stem(scenario: str, solver: str) -> str:
    return f"{slug(scenario)}__{slug(solver)}"


def _atomic_write(path: Path, write) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        write(f)
    os.replace(tmp, path)


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    return str(value)


def dumps(data) -> bytes:
    return json.dumps(data, indent=1, default=_json_default).encode()


def write_manifest(out, settings: dict) -> None:
    r = root(out)
    r.mkdir(parents=True, exist_ok=True)
    data = {"store_version": STORE_VERSION, **settings}
    _atomic_write(r / MANIFEST, lambda f: f.write(dumps(data)))


def read_manifest(out) -> dict | None:
    path = root(out) / MANIFEST
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise BenchError(
            f"{path}: unreadable manifest ({exc}); remove {root(out)} to start over"
        ) from None
    if data.get("store_version") != STORE_VERSION:
        raise BenchError(
            f"{path}: stored with format {data.get('store_version')}, "
            f"this hqp reads {STORE_VERSION}; re-run without --resume"
        )
    return data


def clear(out) -> None:
    """Remove every stored pair (a fresh, non-resumed benchmark): ``runs/`` is ours alone."""
    shutil.rmtree(root(out), ignore_errors=True)


def _public_params(task_params: dict) -> dict:
    """The tasks' parameters as JSON can hold them: public attributes only (a task's private
    caches, e.g. selection matrices keyed by tuples, are neither parameters nor JSON-able)."""
    out = {}
    for name, params in task_params.items():
        kept = {}
        for key, value in params.items():
            if key.startswith("_"):
                continue
            try:
                json.dumps(value, default=_json_default)
            except (TypeError, ValueError):
                continue
            kept[key] = value
        out[name] = kept
    return out


def save(out, outcome: PairOutcome) -> None:
    """Store one finished pair (arrays and stacks first, the JSON that marks it done last)."""
    r = root(out)
    r.mkdir(parents=True, exist_ok=True)
    rec = outcome.record
    base = r / stem(rec.scenario, rec.solver)
    arrays = {"step_time": rec.step_time, "solve_time": rec.solve_time}
    meta = None
    if outcome.trajectory is not None:
        arrays.update({f"col:{k}": v for k, v in outcome.trajectory.columns.items()})
        meta = {k: getattr(outcome.trajectory, k) for k in TRAJECTORY_META}
        meta["task_params"] = _public_params(meta["task_params"])
    _atomic_write(base.with_suffix(".npz"), lambda f: np.savez_compressed(f, **arrays))  # type: ignore[arg-type]
    if outcome.stacks:
        _atomic_write(base.with_suffix(".stacks.pkl"), lambda f: pickle.dump(outcome.stacks, f))
    data = {
        "scenario": rec.scenario,
        "solver": rec.solver,
        "row": rec.row,
        "per_level": rec.per_level,
        "trajectory": meta,
    }
    _atomic_write(base.with_suffix(".json"), lambda f: f.write(dumps(data)))


def load(out, scenario: str, solver: str, trajectory: bool = True) -> PairOutcome | None:
    """The stored pair, or None when it has not finished (no JSON, or unreadable files)."""
    base = root(out) / stem(scenario, solver)
    try:
        data = json.loads(base.with_suffix(".json").read_text())
        with np.load(base.with_suffix(".npz")) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError):
        return None
    rec = Record(
        scenario,
        solver,
        data["row"],
        data["per_level"],
        arrays.pop("step_time"),
        arrays.pop("solve_time"),
    )
    traj = None
    columns = {k[4:]: v for k, v in arrays.items() if k.startswith("col:")}
    if trajectory and data.get("trajectory") is not None and columns:
        from hqp.scenarios.simulator import Trajectory

        traj = Trajectory(columns=columns, **data["trajectory"])
    stacks = []
    pkl = base.with_suffix(".stacks.pkl")
    if pkl.exists():
        with open(pkl, "rb") as f:
            stacks = pickle.load(f)
    return PairOutcome(rec, traj, stacks)


def drop_trajectory(out, scenario: str, solver: str) -> None:
    """Keep only the per-step times of a pair whose trajectory no figure needs (disk space:
    a full-benchmark trajectory is ~3 MB compressed)."""
    path = (root(out) / stem(scenario, solver)).with_suffix(".npz")
    try:
        with np.load(path) as z:
            arrays = {k: z[k] for k in ("step_time", "solve_time")}
    except (OSError, ValueError, KeyError):
        return
    _atomic_write(path, lambda f: np.savez_compressed(f, **arrays))
