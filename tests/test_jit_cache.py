"""The kernel's numba cache is dropped when any kernel source changes (hqp/_jit_cache.py)."""

from pathlib import Path

from hqp import _jit_cache


def _tree(tmp_path: Path) -> tuple[Path, list[Path]]:
    sources = []
    for name in ("_linalg", "_kernel"):
        path = tmp_path / f"{name}.py"
        path.write_text(f"# {name}\n")
        sources.append(path)
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    return cache, sources


def _cached(cache: Path) -> None:
    for name in (
        "_linalg.pivoted_qr-20.py311.nbi",
        "_kernel.solve-265.py311.1.nbc",
        "other.f-1.py311.nbi",
    ):
        (cache / name).write_text("x")


def test_a_changed_callee_file_drops_every_cached_kernel_file(tmp_path):
    cache, sources = _tree(tmp_path)
    _jit_cache.invalidate_if_stale(cache, sources)  # first use: stamp written
    _cached(cache)
    assert not _jit_cache.invalidate_if_stale(cache, sources)  # unchanged sources: kept
    assert len(list(cache.glob("*.nb?"))) == 3
    sources[0].write_text("# _linalg, edited\n")  # only the callee's file changes
    assert _jit_cache.invalidate_if_stale(cache, sources)
    assert [p.name for p in cache.glob("*.nb?")] == ["other.f-1.py311.nbi"]  # not a kernel's


def test_an_unreadable_stamp_counts_as_stale(tmp_path):
    cache, sources = _tree(tmp_path)
    _cached(cache)
    (cache / _jit_cache.STAMP_NAME).write_text("not a digest\n")
    assert _jit_cache.invalidate_if_stale(cache, sources)
    assert (cache / _jit_cache.STAMP_NAME).read_text().strip() == _jit_cache.sources_stamp(sources)


def test_the_kernel_modules_are_the_files_that_call_each_other():
    here = Path(_jit_cache.__file__).parent
    for module in _jit_cache.KERNEL_MODULES:
        text = (here / f"{module}.py").read_text()
        assert "_jit_cache.guard(" in text, module
