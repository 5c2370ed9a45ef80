"""The processor's cycle counter inside the compiled cascade, for ``Solution.level_times``
(docs/performance.md, "Kernel driver (issue 9j)").

numba's nopython code has no clock of its own; a C clock reached through ctypes/cffi is a
dynamic global, which numba cannot cache on disk. :func:`cycles` is an intrinsic instead: it
emits LLVM's ``llvm.readcyclecounter`` (``rdtsc`` on x86-64, ~20 cycles, cacheable like any
compiled code). x86-64 processors of the last fifteen years count at a constant rate
(``constant_tsc``/``nonstop_tsc``); other architectures may trap on that instruction in user
space, so there :func:`cycles` is the constant 0 and the kernel reports no level times.
:func:`seconds_per_tick` converts counts to seconds, calibrated once per process against
``time.perf_counter`` on the first read of a kernel solution's ``level_times``.
"""

from __future__ import annotations

import platform
import time

from llvmlite import ir  # type: ignore[import-untyped]
from numba import njit, types
from numba.extending import intrinsic

from . import _jit_cache

#: Whether this machine's cycle counter is read (elsewhere :func:`cycles` is 0).
COUNTER = platform.machine().lower() in ("x86_64", "amd64")
#: Wall time of the calibration of :func:`seconds_per_tick` (s).
CALIBRATION_S = 0.002

_per_tick: list[float | None] = []


@intrinsic
def cycles(typingctx):  # pragma: no cover - compiled
    """The cycle counter (int64), or 0 where it is not read (:data:`COUNTER`)."""

    def codegen(context, builder, signature, args):
        if not COUNTER:
            return ir.Constant(ir.IntType(64), 0)
        fnty = ir.FunctionType(ir.IntType(64), [])
        fn = builder.module.declare_intrinsic("llvm.readcyclecounter", fnty=fnty)
        return builder.call(fn, [])

    return types.int64(), codegen


@njit(cache=True)
def read_counter():  # pragma: no cover - compiled
    """:func:`cycles` from Python."""
    return cycles()


def seconds_per_tick() -> float | None:
    """Seconds per count of :func:`cycles`: counts over :data:`CALIBRATION_S` of
    ``perf_counter``, once per process; None where the counter does not advance."""
    if not _per_tick:
        read_counter()  # compiled (or loaded) before the calibration starts
        t0, c0 = time.perf_counter(), read_counter()
        while time.perf_counter() - t0 < CALIBRATION_S:
            pass
        c1, t1 = read_counter(), time.perf_counter()
        _per_tick.append((t1 - t0) / (c1 - c0) if c1 > c0 else None)
    return _per_tick[0]


# numba does not see changes in the other kernel files: hqp/_jit_cache.py
_jit_cache.guard(read_counter)
