"""Stored sweep results: ``sweep.json`` (what the campaign is) and ``rows.jsonl`` (one JSON line
per finished sample × solver, appended and flushed as each run finishes).

An interrupted campaign leaves at worst a partial last line: :func:`read_rows` skips it, the
next :class:`RowWriter` cuts it before appending, and the run whose line it was is simply run
again by ``--resume``.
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
    """The stored rows (first one of each sample × solver), in the order they finished.

    A line that is not complete JSON (an interrupted write, or the line a running campaign is
    writing right now) is skipped, never an error: reading never changes the file."""
    path = Path(out) / ROWS
    if not path.exists():
        return []
    rows, seen = [], set()
    for line in path.read_bytes().split(b"\n"):
        try:
            row = json.loads(line)
            key = (row["sample"], row["solver"])
        except (ValueError, KeyError, TypeError):
            continue
        if key not in seen:
            seen.add(key)
            rows.append(row)
    return rows


class RowWriter:
    """Appends one JSON line per finished run, flushed to disk at once. Opening it first cuts
    a partial last line left by an interrupted campaign, so that appending goes on cleanly."""

    def __init__(self, out):
        path = Path(out) / ROWS
        if path.exists():
            raw = path.read_bytes()
            end = raw.rfind(b"\n") + 1
            if end != len(raw):
                with open(path, "r+b") as f:
                    f.truncate(end)
        self._file = open(path, "a")  # noqa: SIM115 (closed by close())

    def write(self, row: dict) -> None:
        # NaN stays NaN (Python's JSON writes and reads it; floats round-trip exactly)
        self._file.write(json.dumps(row, default=_default) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        self._file.close()
