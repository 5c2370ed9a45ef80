"""Keeps numba's on-disk cache of the cascade kernel consistent with its sources.

numba invalidates a cached function only when *its own* source file changes; a change in a
function it calls from another file goes unnoticed (numba/numba#8396, not merged), so after an
edit of ``_linalg.py`` or an upgrade of hqp a cached ``_kernel.solve`` could keep running the
old machine code. The cascade kernel is split over :data:`KERNEL_MODULES`; each of them calls
:func:`guard` right after defining its compiled functions (before any is compiled or loaded).
The first call of a process compares one stamp — the SHA-256 of every kernel source — with the
one kept in the cache folder and, when they differ, deletes every cached file of those modules,
so numba recompiles them all (docs/performance.md, "The compiled cascade kernel").
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path

#: The modules of the compiled cascade, which call each other's compiled functions.
KERNEL_MODULES = (
    "_clock",
    "_linalg",
    "_active_set",
    "_primal_set",
    "_closed_form",
    "_warm_set",
    "_handover",
    "_kernel",
)
#: File (in the cache folder) holding the stamp of the sources the cached files were built from.
STAMP_NAME = "hqp-kernel-sources.sha256"

_checked: set[str] = set()


def sources_stamp(sources: Sequence[Path]) -> str:
    """SHA-256 over the bytes of ``sources``, in order."""
    digest = hashlib.sha256()
    for path in sources:
        digest.update(path.read_bytes())
    return digest.hexdigest()


def invalidate_if_stale(cache_dir: Path, sources: Sequence[Path]) -> bool:
    """Delete the cached files (``<module>.*.nbi`` / ``.nbc``) of ``sources`` in ``cache_dir``
    unless its stamp matches them; write the new stamp. True when files were deleted."""
    stamp = sources_stamp(sources)
    stamp_file = cache_dir / STAMP_NAME
    if stamp_file.is_file() and stamp_file.read_text().strip() == stamp:
        return False
    deleted = False
    for source in sources:
        for cached in (
            *cache_dir.glob(f"{source.stem}.*.nbi"),
            *cache_dir.glob(f"{source.stem}.*.nbc"),
        ):
            cached.unlink(missing_ok=True)  # another process may have deleted it first
            deleted = True
    cache_dir.mkdir(parents=True, exist_ok=True)
    stamp_file.write_text(stamp + "\n")
    return deleted


def guard(dispatcher) -> None:
    """Run :func:`invalidate_if_stale` once per process for the cache folder of ``dispatcher``
    (any ``@njit(cache=True)`` function of a kernel module)."""
    cache_dir = Path(dispatcher._cache._cache_path)  # numba's choice: __pycache__ or user-wide
    if str(cache_dir) in _checked:
        return
    _checked.add(str(cache_dir))
    here = Path(__file__).resolve().parent
    try:
        invalidate_if_stale(cache_dir, [here / f"{m}.py" for m in KERNEL_MODULES])
    except OSError:  # a read-only cache folder: numba does not write there either
        pass
