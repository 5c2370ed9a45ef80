"""Compiled reference rates of the pose tasks, :class:`.tasks_arm.ToolPosition` and
:class:`.tasks_vehicle.VehiclePosition` (docs/performance.md, issue 9i); module-level so that
numba's on-disk cache can keep them.

Each reference is one or two 3 × 3 products, a versor lemma, the position error and two
saturations: ~15 numpy calls on 3-vectors and 3 × 3 matrices (~8 µs alone, ~15 µs in the mission
loop, all call overhead). One compiled call does the same arithmetic in ~1 µs.

Not bit for bit the numpy path: numpy's 3 × 3 products are BLAS calls, and OpenBLAS accumulates
them with fused multiply-adds (one rounding per term less) while these loops round every
product (numba compiles without fast-math: no contraction). The two differ by round-off
(~1e-16 of the entries; not at all where a factor is the identity, as a level vehicle goal);
tests/test_pose_compiled.py checks the compiled rows against an independent numpy evaluation
(``hqp.rotations``' versor lemma and saturation) to 1e-14 on random states, that an error of
1e-12 is caught, and each ``py_func`` (the uncompiled function) bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _rotation_rate(M, gain, sin_eps, out, at):  # pragma: no cover (compiled)
    """``out[at:at + 3] = −gain·ρ`` for the versor lemma ``ρ`` of ``M = R2 R1ᵀ``
    (:func:`scenarios.task_base.versor_lemma_floats`: ``σ/2 = vee(M − Mᵀ)/2``, ``s = ‖σ/2‖``,
    ``c = (tr M − 1)/2``, ``ρ = (σ/2)·atan2(s, c)/s``, 0 for ``s ≤ sin_eps`` and ``c > 0``);
    False (nothing written) at antiparallel frames, the reference's special case."""
    hx, hy, hz = (M[2, 1] - M[1, 2]) / 2.0, (M[0, 2] - M[2, 0]) / 2.0, (M[1, 0] - M[0, 1]) / 2.0
    s = math.sqrt(hx * hx + hy * hy + hz * hz)
    c = (M[0, 0] + M[1, 1] + M[2, 2] - 1.0) / 2.0
    if s > sin_eps:
        angle = math.atan2(s, c)  # (the reference's order of operations: ρ first, then −gain)
        out[at] = gain * -(hx * angle / s)
        out[at + 1] = gain * -(hy * angle / s)
        out[at + 2] = gain * -(hz * angle / s)
    elif c > 0.0:
        out[at] = out[at + 1] = out[at + 2] = 0.0
    else:
        return False
    return True


@njit(cache=True)
def _saturate(out, at, limit):  # pragma: no cover (compiled)
    """``out[at:at + 3]`` scaled by ``limit / max|xᵢ|`` when that maximum exceeds ``limit``
    (:func:`hqp.rotations.saturate`, :func:`scenarios.task_base.saturated`)."""
    peak = max(abs(out[at]), abs(out[at + 1]), abs(out[at + 2]))
    if peak > limit:
        scale = limit / peak
        for i in range(at, at + 3):
            out[i] *= scale


@njit(cache=True)
def tool_rows(wRv, vTt, eta, goal, gain, limit, sin_eps, out):  # pragma: no cover (compiled)
    """Fill ``out`` (6,) with ``ẋ = [sat(−gain ρ); sat(gain lin)]`` of the tool task and return
    ``(‖lin‖, ok)``; ``ok = False`` (``out`` unspecified) at antiparallel frames, which the
    caller leaves to :func:`hqp.rotations.versor_lemma`.

    ``goal`` (4 × 3) holds ``wRg`` (rows 0–2) and ``ʷp_g`` (row 3). ``ρ = ρ(vRg, vRt)`` with
    ``vRg = wRvᵀ wRg`` (:func:`_rotation_rate` of ``M = vRt vRgᵀ``), ``lin = wRvᵀ(ʷp_g − ʷp_v)
    − ᵛp_t`` with ``ʷp_v = η[:3]``, each block saturated at ``limit``.
    """
    vRg = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            vRg[i, j] = wRv[0, i] * goal[0, j] + wRv[1, i] * goal[1, j] + wRv[2, i] * goal[2, j]
    M = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            M[i, j] = vTt[i, 0] * vRg[j, 0] + vTt[i, 1] * vRg[j, 1] + vTt[i, 2] * vRg[j, 2]
    if not _rotation_rate(M, gain, sin_eps, out, 0):
        return 0.0, False
    dx, dy, dz = goal[3, 0] - eta[0], goal[3, 1] - eta[1], goal[3, 2] - eta[2]
    error = 0.0
    for i in range(3):
        lin = wRv[0, i] * dx + wRv[1, i] * dy + wRv[2, i] * dz - vTt[i, 3]
        error += lin * lin
        out[3 + i] = gain * lin
    _saturate(out, 0, limit)
    _saturate(out, 3, limit)
    return math.sqrt(error), True


@njit(cache=True)
def vehicle_rows(wRv, eta, goal, gain, limits, sin_eps, J, out):  # pragma: no cover (compiled)
    """The vehicle-position task's rows: ``J`` (m × nv, zeros on entry) gets ``wRv`` on the
    linear and/or angular velocity columns, ``out`` (m,) ``ẋ = [sat(gain lin); sat(−gain ρ)]``
    (the selected blocks, linear first); returns ``(‖lin‖, ok)``, ``ok = False`` (nothing
    valid) at antiparallel frames, left to :func:`hqp.rotations.versor_lemma`.

    ``goal`` (4 × 3): ``wRg`` and ``ʷp_g``; ``limits = (linear, angular)`` saturations, either
    negative to leave that block out. ``lin = ʷp_g − ʷp_v`` (world frame), ``ρ = ρ(wRg, wRv)``
    (:func:`_rotation_rate` of ``M = wRv wRgᵀ``).
    """
    n = J.shape[1] - 6
    dx, dy, dz = goal[3, 0] - eta[0], goal[3, 1] - eta[1], goal[3, 2] - eta[2]
    row = 0
    if limits[0] >= 0.0:
        out[0], out[1], out[2] = gain * dx, gain * dy, gain * dz
        _saturate(out, 0, limits[0])
        for i in range(3):
            for j in range(3):
                J[i, n + j] = wRv[i, j]
        row = 3
    if limits[1] >= 0.0:
        M = np.empty((3, 3))
        for i in range(3):
            for j in range(3):
                M[i, j] = wRv[i, 0] * goal[j, 0] + wRv[i, 1] * goal[j, 1] + wRv[i, 2] * goal[j, 2]
        if not _rotation_rate(M, gain, sin_eps, out, row):
            return 0.0, False
        _saturate(out, row, limits[1])
        for i in range(3):
            for j in range(3):
                J[row + i, n + 3 + j] = wRv[i, j]
    return math.sqrt(dx * dx + dy * dy + dz * dz), True
