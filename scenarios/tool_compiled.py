"""Compiled rows of :class:`.tasks_arm.ToolPosition` (docs/performance.md, issue 9i);
module-level so that numba's on-disk cache can keep it.

The tool task's reference is two 3 × 3 products, a versor lemma, a 3 × 3 matrix–vector product
and two saturations: ~15 numpy calls on 3-vectors and 3 × 3 matrices (~8 µs alone, ~15 µs in the
mission loop, all call overhead). One compiled call does the same arithmetic in ~1 µs.

Not bit for bit the numpy path: numpy's 3 × 3 products are BLAS calls, and OpenBLAS accumulates
them with fused multiply-adds (one rounding per term less) while these loops round every
product (numba compiles without fast-math: no contraction). The two differ by round-off
(~1e-16 of the entries); tests/test_tool_compiled.py checks the compiled rows against an
independent numpy evaluation (``hqp.rotations.cart_error`` of the 4 × 4 poses) to 1e-14 on
random states, and that an error of 1e-12 is caught. ``tool_rows.py_func`` is the uncompiled
function.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def tool_rows(wRv, vTt, eta, goal, gain, limit, sin_eps, out):  # pragma: no cover (compiled)
    """Fill ``out`` (6,) with ``ẋ = [sat(−gain ρ); sat(gain lin)]`` and return
    ``(‖lin‖, ok)``; ``ok = False`` (``out`` unspecified) at antiparallel frames, which the
    caller leaves to :func:`hqp.rotations.versor_lemma`.

    ``goal`` (4 × 3) holds ``wRg`` (rows 0–2) and ``ʷp_g`` (row 3). With ``vRg = wRvᵀ wRg``,
    ``M = vRt vRgᵀ``: ``σ/2 = vee(M − Mᵀ)/2``, ``s = ‖σ/2‖``, ``c = (tr M − 1)/2``,
    ``ρ = (σ/2)·atan2(s, c)/s`` (0 for ``s ≤ sin_eps``, ``c > 0``) — the versor lemma
    ``ρ(vRg, vRt)`` of :func:`scenarios.task_base.versor_lemma_floats` —, and
    ``lin = wRvᵀ(ʷp_g − ʷp_v) − ᵛp_t``, ``ʷp_v = η[:3]``. ``sat`` scales a block by
    ``limit / max|xᵢ|`` when that maximum exceeds ``limit`` (:func:`hqp.rotations.saturate`).
    """
    vRg = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            vRg[i, j] = wRv[0, i] * goal[0, j] + wRv[1, i] * goal[1, j] + wRv[2, i] * goal[2, j]
    M = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            M[i, j] = vTt[i, 0] * vRg[j, 0] + vTt[i, 1] * vRg[j, 1] + vTt[i, 2] * vRg[j, 2]
    hx, hy, hz = (M[2, 1] - M[1, 2]) / 2.0, (M[0, 2] - M[2, 0]) / 2.0, (M[1, 0] - M[0, 1]) / 2.0
    s = math.sqrt(hx * hx + hy * hy + hz * hz)
    c = (M[0, 0] + M[1, 1] + M[2, 2] - 1.0) / 2.0
    if s > sin_eps:
        angle = math.atan2(s, c)  # (the reference's order of operations: ρ first, then −gain)
        out[0], out[1], out[2] = (
            gain * -(hx * angle / s),
            gain * -(hy * angle / s),
            gain * -(hz * angle / s),
        )
    elif c > 0.0:
        out[0] = out[1] = out[2] = 0.0
    else:
        return 0.0, False
    dx, dy, dz = goal[3, 0] - eta[0], goal[3, 1] - eta[1], goal[3, 2] - eta[2]
    error = 0.0
    for i in range(3):
        lin = wRv[0, i] * dx + wRv[1, i] * dy + wRv[2, i] * dz - vTt[i, 3]
        error += lin * lin
        out[3 + i] = gain * lin
    for b in range(0, 6, 3):  # the saturation of each block
        peak = max(abs(out[b]), abs(out[b + 1]), abs(out[b + 2]))
        if peak > limit:
            scale = limit / peak
            for i in range(b, b + 3):
                out[i] *= scale
    return math.sqrt(error), True
