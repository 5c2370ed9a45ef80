"""Stored sweep results: ``sweep.json`` (what the campaign is) and ``rows.jsonl`` (one JSON line
per finished sample × solver, appended and flushed as each run finishes).

An interrupted campaign leaves at worst a partial last line: :func:`read_rows` drops it (and
truncates the file to its last complete line, so that appending goes on cleanly), and the runs
whose line is missing are simply run again by ``--resume``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from .solvers import BenchError

MANIFEST = "sweep.json"
ROWS = "rows.jsonl"
STORE_VERSION = 1


def is_sweep(out) -> bool:
    return (Path(out) / MANIFEST).is_file()


def _default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def write_manifest(out, manifest: dict) -> None:
    path = Path(out) / MANIFEST
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(
        json.dumps({"store_version": STORE_VERSION, **manifest}, indent=1, default=_default)
    )
    os.replace(tmp, path)


def read_manifest(out) -> dict | None:
    path = Path(out) / MANIFEST
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise BenchError(f"{path}: unreadable ({exc})") from None
    if data.get("store_version") != STORE_VERSION:
        raise BenchError(f"{path}: format {data.get('store_version')}, expected {STORE_VERSION}")
    return data


def read_rows(out) -> list[dict]:
    """The stored rows (first one of each sample × solver), in the order they finished."""
    path = Path(out) / ROWS
    if not path.exists():
        return []
    raw = path.read_bytes()
    complete = raw[: raw.rfind(b"\n") + 1]
    if len(complete) != len(raw):  # an interrupted write: drop the partial line
        with open(path, "r+b") as f:
            f.truncate(len(complete))
    rows, seen = [], set()
    for line in complete.decode().splitlines():
        if not line.strip():
            continue
        row = json.loads(line)
        key = (row["sample"], row["solver"])
        if key not in seen:
            seen.add(key)
            rows.append(row)
    return rows


class RowWriter:
    """Appends one JSON line per finished run, flushed to disk at once."""

    def __init__(self, out):
        self._file = open(Path(out) / ROWS, "a")  # noqa: SIM115 (closed by close())

    def write(self, row: dict) -> None:
        # NaN stays NaN (Python's JSON writes and reads it; floats round-trip exactly)
        self._file.write(json.dumps(row, default=_default) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        self._file.close()
