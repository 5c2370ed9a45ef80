"""Raised-cosine smooth steps used for activations (docs/icat.md).

``inc`` rises from ``ymin`` (for ``x ≤ xmin``) to ``ymax`` (for ``x ≥ xmax``); ``dec`` is its
mirror. Both are C¹ (zero slope at the ends) and vectorised over ``x``.
"""

from __future__ import annotations

import math

import numpy as np


def inc(xmin, xmax, ymin, ymax, x):
    """Increasing bell: ``ymin`` below ``xmin``, ``ymax`` above ``xmax``, raised cosine between."""
    if (
        isinstance(x, float | int)
        and isinstance(xmin, float | int)
        and isinstance(xmax, float | int)
    ):
        s = min(max((x - xmin) / (xmax - xmin), 0.0), 1.0)  # scalar path: no array overhead
        return (ymax - ymin) * (0.5 * math.cos(math.pi * s + math.pi) + 0.5) + ymin
    x = np.asarray(x, dtype=float)
    s = np.clip((x - xmin) / (np.asarray(xmax, float) - xmin), 0.0, 1.0)
    y = (ymax - ymin) * (0.5 * np.cos(np.pi * s + np.pi) + 0.5) + ymin
    return y if y.ndim else float(y)


def dec(xmin, xmax, ymin, ymax, x):
    """Decreasing bell: ``ymax`` below ``xmin``, ``ymin`` above ``xmax``, raised cosine between."""
    if (
        isinstance(x, float | int)
        and isinstance(xmin, float | int)
        and isinstance(xmax, float | int)
    ):
        s = min(max((x - xmin) / (xmax - xmin), 0.0), 1.0)
        return (ymax - ymin) * (0.5 * math.cos(math.pi * s) + 0.5) + ymin
    x = np.asarray(x, dtype=float)
    s = np.clip((x - xmin) / (np.asarray(xmax, float) - xmin), 0.0, 1.0)
    y = (ymax - ymin) * (0.5 * np.cos(np.pi * s) + 0.5) + ymin
    return y if y.ndim else float(y)
