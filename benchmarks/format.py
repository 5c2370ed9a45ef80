"""Formatting of report cells and Markdown tables (no numbers are computed here)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TypeGuard

import numpy as np


def isnum(v) -> TypeGuard[float]:
    """A real number (not a bool)."""
    return isinstance(v, int | float | np.floating | np.integer) and not isinstance(v, bool)


def finite(v) -> bool:
    """A real number that is not NaN."""
    return isnum(v) and not math.isnan(v)


def num(row: dict, key: str) -> float:
    """``row[key]`` as a float; NaN when missing or not a number."""
    v = row.get(key)
    return float(v) if isnum(v) else math.nan


def fmt(v, kind: str = "g") -> str:
    """One table cell: ``us`` (integer µs), ``pct``, ``e`` (scientific), ``s`` (seconds, 2
    decimals) or ``g`` (4 significant digits); missing and NaN are ``–``, bools ✓/✗."""
    if v is None or v == "":
        return "–"
    if isinstance(v, bool | np.bool_):
        return "✓" if v else "✗"
    if not isnum(v):
        return str(v)
    v = float(v)
    if math.isnan(v):
        return "–"
    if math.isinf(v):
        return "∞" if v > 0 else "−∞"
    if kind == "us":
        return f"{v:.0f}"
    if kind == "pct":
        return f"{v:.1f} %"
    if kind == "e":
        return "0" if v == 0 else f"{v:.1e}"
    if kind == "s":
        return f"{v:.2f}"
    return f"{v:.4g}"


def table(header: list[str], rows: list[list[str]], align: str | None = None) -> str:
    """A Markdown table; ``align`` one letter per column (``l``/``r``), default ``lrr…``."""
    align = align or ("l" + "r" * (len(header) - 1))
    sep = ["---:" if a == "r" else ":---" for a in align]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(sep) + " |"]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return "\n".join(lines)


def rel(path, out: Path) -> str:
    """``path`` relative to the output folder (links in report.md)."""
    try:
        return str(Path(path).relative_to(out))
    except ValueError:
        return str(path)
