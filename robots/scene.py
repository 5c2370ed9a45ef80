"""The scenes of docs/scenes.md: the rock and the pipe, the seafloor height field and the altitude
sensor. Units are metres; world z points up (depths are negative).

Seafloor height at (x, y)::

    z_floor = −40.2 + 4.6·G(48.5, 12.5, 3, 3) + 6.5·G(49.2, 0, 6, 2.5) + 3.9·G(50, −13.5, 4, 4)
    G(cx, cy, sx, sy) = exp(−(x−cx)²/(2sx²) − (y−cy)²/(2sy²))

The altitude sensor (ROBUST) casts a ray from the vehicle origin along −z_v and returns the
range ``d`` to the floor; the controller's altitude is the course's projection
``a = [0 0 1]·wRv·[0, 0, d]ᵀ = d·cos(tilt)``, which equals the true vertical clearance only on
a flat floor (or with the vehicle level); evaluation uses :meth:`Seafloor.clearance`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .errors import ConfigurationError
from .validation import homogeneous_matrix, scalar, vector

#: Centre of the rock (nodule) to reach with the tool, world frame (m).
ROCK_CENTER = np.array([12.2025, 37.3748, -39.886])
ROCK_RADIUS = 0.3
#: Centre of the DexROV pipe, world frame (m).
PIPE_CENTER = np.array([-1.94, 10.66, -31.47])
PIPE_RADIUS = 0.3


@dataclass(frozen=True)
class Bump:
    """``amplitude · G(cx, cy, sx, sy)``: a Gaussian bump of the floor (m)."""

    amplitude: float
    cx: float
    cy: float
    sx: float
    sy: float


DEFAULT_BASE_HEIGHT = -40.2
DEFAULT_BUMPS: tuple[Bump, ...] = (
    Bump(4.6, 48.5, 12.5, 3.0, 3.0),
    Bump(6.5, 49.2, 0.0, 6.0, 2.5),
    Bump(3.9, 50.0, -13.5, 4.0, 4.0),
)


class Seafloor:
    """A height field ``z = base + Σ bumps`` (default: the docs/scenes.md floor)."""

    def __init__(
        self, base_height: float = DEFAULT_BASE_HEIGHT, bumps: Sequence[Bump] = DEFAULT_BUMPS
    ) -> None:
        self.base_height = float(base_height)
        self.bumps = tuple(bumps)
        # Lipschitz bound of the height: |∇(A·G)| ≤ |A|·e^(−1/2)/min(sx, sy) (max of r·e^(−r²/2))
        self.slope_bound = sum(
            abs(b.amplitude) * math.exp(-0.5) / min(b.sx, b.sy) for b in self.bumps
        )
        self._params = np.array([[b.amplitude, b.cx, b.cy, b.sx, b.sy] for b in self.bumps])

    def height(self, x, y):
        """Floor height at ``(x, y)`` (m); numpy-broadcasting, a float for scalar input."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        z = np.full(np.broadcast(x, y).shape, self.base_height)
        for amplitude, cx, cy, sx, sy in self._params:
            z = z + amplitude * np.exp(-((x - cx) ** 2) / (2 * sx**2) - (y - cy) ** 2 / (2 * sy**2))
        return float(z) if z.ndim == 0 else z

    def _height_scalar(self, x: float, y: float) -> float:
        # the ray marcher's inner loop: plain floats are ~10x faster than numpy here
        z = self.base_height
        for b in self.bumps:
            z += b.amplitude * math.exp(
                -((x - b.cx) ** 2) / (2 * b.sx * b.sx) - (y - b.cy) ** 2 / (2 * b.sy * b.sy)
            )
        return z

    def clearance(self, p):
        """True vertical clearance ``p_z − z_floor(p_x, p_y)`` of point(s) ``p`` (…, 3), m."""
        p = np.asarray(p, dtype=float)
        if p.shape[-1:] != (3,):
            raise ConfigurationError(f"clearance needs points of shape (..., 3), got {p.shape}")
        return p[..., 2] - self.height(p[..., 0], p[..., 1])

    def raycast(self, origin, direction, max_range: float = 100.0, min_step: float = 0.01) -> float:
        """Distance (m) along the ray ``origin + t·d̂`` (``d̂`` = unit ``direction``) to the first
        point of the floor with ``t ∈ [0, max_range]``; ``math.inf`` if there is none, 0 if the
        origin is on or below the floor.

        March with steps ``f(t)/L`` where ``f(t) = z(t) − z_floor(x(t), y(t))`` and
        ``L = |d̂_z| + slope_bound·|d̂_xy|`` bounds ``|f'|``: no root can lie within such a step,
        so the first crossing is never skipped. Near the floor the step is at least ``min_step``
        (only a graze less than ``min_step`` long could be missed); the bracketed crossing is
        then refined with Brent's method to ~1e-12 m.
        """
        o = vector("origin", origin, 3)
        d = vector("direction", direction, 3)
        max_range = scalar("max_range", max_range, positive=True)
        norm = float(np.linalg.norm(d))
        if norm == 0.0:
            raise ConfigurationError("raycast direction must be non-zero")
        ox, oy, oz = o
        dx, dy, dz = d / norm
        height = self._height_scalar

        def f(t: float) -> float:
            return oz + t * dz - height(ox + t * dx, oy + t * dy)

        lipschitz = abs(dz) + self.slope_bound * math.hypot(dx, dy)
        t, ft = 0.0, f(0.0)
        if ft <= 0.0:
            return 0.0
        while True:
            t_next = min(t + max(ft / lipschitz, min_step), max_range)
            f_next = f(t_next)
            if f_next <= 0.0:
                if f_next == 0.0:
                    return t_next
                return brentq(f, t, t_next, xtol=1e-12, rtol=4 * np.finfo(float).eps)
            if t_next >= max_range:
                return math.inf
            t, ft = t_next, f_next


class AltitudeSensor:
    """Range sensor at the vehicle origin looking along ``−z_v`` (docs/scenes.md)."""

    def __init__(self, seafloor: Seafloor, max_range: float = 100.0) -> None:
        self.seafloor = seafloor
        self.max_range = scalar("max_range", max_range, positive=True)

    def measure(self, wTv) -> tuple[float, float]:
        """``(d, a)``: range ``d`` along ``−z_v`` (m, ``inf`` for no hit within ``max_range``)
        and the course's altitude ``a = [0 0 1]·wRv·[0, 0, d]ᵀ = d·(wRv)₂₂`` (``inf`` too)."""
        T = homogeneous_matrix("wTv", wTv)
        d = self.seafloor.raycast(T[:3, 3], -T[:3, 2], self.max_range)
        if math.isinf(d):
            return math.inf, math.inf
        return d, d * float(T[2, 2])
