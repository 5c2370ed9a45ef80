"""Shared pytest configuration: every test taking a ``backend`` argument runs on every backend.

The backends under test are osqp, proxsuite (qpsolvers name ``proxqp``), daqp and quadprog. A
backend that :func:`hqp.available_backends` does not list is still collected and *skipped* with
a reason, so a missing solver shows up in the report instead of silently vanishing.
"""

from __future__ import annotations

import pytest

import hqp
from hqp.backends import PREFERRED_BACKENDS, resolve_backend

#: The backends the suite must exercise (qpsolvers names): the project's preferred ones.
CANDIDATE_BACKENDS = PREFERRED_BACKENDS


def _backend_params():
    params = []
    for name in CANDIDATE_BACKENDS:
        try:  # names and aliases are resolved by the library, not re-listed here
            present = resolve_backend(name)
        except hqp.UnknownBackendError:
            present = None
        if present is None:
            params.append(
                pytest.param(
                    name,
                    id=name,
                    marks=pytest.mark.skip(reason=f"backend {name!r} is not installed"),
                )
            )
        else:
            params.append(pytest.param(present, id=name))
    return params


def _parametrized_explicitly(metafunc, name: str) -> bool:
    for mark in metafunc.definition.iter_markers("parametrize"):
        names = mark.args[0] if mark.args else mark.kwargs.get("argnames", "")
        if isinstance(names, str):
            names = [n.strip() for n in names.split(",")]
        if name in names:
            return True
    return False


def pytest_generate_tests(metafunc):
    """Parametrise a ``backend`` argument over CANDIDATE_BACKENDS (unless a test does it)."""
    if "backend" in metafunc.fixturenames and not _parametrized_explicitly(metafunc, "backend"):
        metafunc.parametrize("backend", _backend_params())
