"""Reader for LexLS problem files (``.dat``, jrl-umi3218/lexls ``tests/``).

Sections start with ``#`` lines: ``#nVar``, ``#nObj``, ``#nCtr`` (rows per level), ``#ObjType``
(``100`` simple bounds ``index lb ub flag`` with a 1-based index, ``200`` general rows
``a_1 … a_n lb ub flag``) and ``#OBJECTIVE k``. A bound level becomes one
:class:`~hqp.Inequality` on unit rows; general rows keep their order, runs with ``lb == ub``
becoming :class:`~hqp.Equality` tasks and the others :class:`~hqp.Inequality` tasks. The
active-set flags, ``#SolGuess`` and ``#Solution`` are ignored.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import HqpError
from .tasks import Equality, Inequality, Task

SIMPLE_BOUNDS, GENERAL_ROWS = 100, 200


class LexLSFormatError(HqpError, ValueError):
    """A LexLS file is malformed (message names the file and the section)."""


def read_lexls(path: str | Path) -> list[list[Task]]:
    """Read a LexLS ``.dat`` file into a hierarchy (one level per objective)."""
    path = Path(path)
    sections = _sections(path)
    try:
        n = int(sections["nVar"][0][0])
        counts = [int(c) for c in sections["nCtr"][0]]
        types = [int(t) for t in sections["ObjType"][0]]
    except (KeyError, IndexError, ValueError) as exc:
        raise LexLSFormatError(f"{path}: missing or malformed header ({exc})") from exc
    levels = []
    for k, (count, kind) in enumerate(zip(counts, types, strict=True)):
        rows = sections.get(f"OBJECTIVE {k}")
        if rows is None or len(rows) != count:
            got = "none" if rows is None else len(rows)
            raise LexLSFormatError(f"{path}: OBJECTIVE {k} should have {count} rows, got {got}")
        levels.append(_level(path, k, kind, np.array(rows, dtype=float), n))
    return levels


def _sections(path: Path) -> dict[str, list[list[str]]]:
    sections: dict[str, list[list[str]]] = {}
    current = None
    for line in path.read_text().splitlines():
        line = line.strip()
        if line.startswith("#"):
            current = line[1:].strip()
            sections[current] = []
        elif line and current is not None:
            sections[current].append(line.split())
    return sections


def _level(path: Path, k: int, kind: int, rows: np.ndarray, n: int) -> list[Task]:
    if kind == SIMPLE_BOUNDS:
        J = np.zeros((len(rows), n))
        J[np.arange(len(rows)), rows[:, 0].astype(int) - 1] = 1.0
        lo, up = rows[:, 1], rows[:, 2]
    elif kind == GENERAL_ROWS:
        if rows.shape[1] != n + 3:
            raise LexLSFormatError(f"{path}: OBJECTIVE {k} rows need {n + 3} numbers")
        J, lo, up = rows[:, :n], rows[:, n], rows[:, n + 1]
    else:
        raise LexLSFormatError(f"{path}: OBJECTIVE {k} has unknown type {kind}")
    if kind == SIMPLE_BOUNDS:  # a bound level stays one inequality task (lb == ub allowed)
        return [Inequality(J, lo, up, name=f"objective {k} bounds")]
    # General rows: consecutive runs of equalities (lb == ub) and inequalities, in file order.
    tasks: list[Task] = []
    eq = lo == up
    starts = np.flatnonzero(np.r_[True, eq[1:] != eq[:-1]])
    for a, b in zip(starts, np.r_[starts[1:], len(eq)], strict=True):
        run = slice(int(a), int(b))
        if eq[a]:
            tasks.append(Equality(J[run], lo[run], name=f"objective {k} rows {a + 1}-{b}"))
        else:
            tasks.append(
                Inequality(J[run], lo[run], up[run], name=f"objective {k} rows {a + 1}-{b}")
            )
    return tasks
