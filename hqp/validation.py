"""Turning user input into arrays, once for the whole package: real float64 copies or an error.

Every public entry point (tasks, robot models, scenario files) reads arrays through
:func:`real_array`, so the same mistake gets the same error everywhere: a string or a complex
number is a :class:`DataTypeError`, a ragged list a :class:`ShapeError`; callers add their own
shape and finiteness rules and the context (``what``) that names the input.
"""

from __future__ import annotations

import numpy as np

from .errors import DataTypeError, ShapeError


def real_array(what: str, value) -> np.ndarray:
    """A float64 *copy* of ``value`` (the caller owns it); real numbers only.

    Complex values would lose their imaginary part and strings would be parsed or fail with
    numpy's own error: both are :class:`DataTypeError` naming ``what``.
    """
    if isinstance(value, str | bytes):
        raise DataTypeError(f"{what} must be numbers, got the string {value!r}")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested lists
        raise ShapeError(f"{what} is not a rectangular array ({exc})") from exc
    if raw.dtype.kind not in "biuf":
        kind = "complex" if raw.dtype.kind == "c" else f"non-numeric ({raw.dtype})"
        raise DataTypeError(f"{what} must be real numbers, got {kind} values")
    return np.array(raw, dtype=np.float64, copy=True)
