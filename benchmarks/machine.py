"""Machine and version information for the report (what qpbenchmark records, and the load)."""

from __future__ import annotations

import os
import platform
import subprocess
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path

import hqp

PACKAGES = ("numpy", "scipy", "qpsolvers", "pin", "matplotlib", "tqdm", "pyyaml")
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def load_average() -> str:
    try:
        return " / ".join(f"{x:.2f}" for x in os.getloadavg())
    except (OSError, AttributeError):
        return "n/a"


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "not installed"


def _blas() -> str:
    try:
        import numpy as np

        config = np.show_config(mode="dicts")
        blas = config.get("Build Dependencies", {}).get("blas", {})
        name, version = blas.get("name", ""), blas.get("version", "")
        return f"{name} {version}".strip() or "unknown"
    except Exception:  # older numpy: no dict mode
        return "unknown"


def _git(*args: str) -> str:
    root = Path(__file__).resolve().parent.parent
    try:
        out = subprocess.run(
            ["git", *args], cwd=root, capture_output=True, text=True, timeout=5, check=True
        )
        return out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def info() -> dict:
    """A snapshot of the machine, the interpreter, the packages and every QP backend."""
    from hqp.cli import backend_versions

    cores_usable: int | None
    try:
        cores_usable = len(os.sched_getaffinity(0))
    except AttributeError:
        cores_usable = os.cpu_count()
    commit = _git("rev-parse", "--short", "HEAD")
    dirty = bool(_git("status", "--porcelain", "--untracked-files=no")) if commit else False
    return {
        "date_utc": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC"),
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "cores_usable": cores_usable,
        "load_average": load_average(),
        "os": platform.platform(),
        "python": f"{platform.python_implementation()} {platform.python_version()}",
        "blas": _blas(),
        "threads": {v: os.environ.get(v, "unset") for v in THREAD_VARIABLES},
        "hqp": hqp.__version__,
        "git": f"{commit}{' (modified)' if dirty else ''}" if commit else "n/a",
        "packages": {p: _version(p) for p in PACKAGES},
        "backends": backend_versions(),
    }
