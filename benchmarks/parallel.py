"""Where the benchmark's independent runs execute: in process, in local worker processes, or
on a Dask distributed cluster (docs/scale.md).

Every run of ``hqp bench`` (one scenario × solver) and of ``hqp sweep`` (one sample × solver)
is a pure function of its task description: same task, same numbers, whichever worker runs it
and in whatever order. The executors here only decide *where* the tasks run; they yield
``(index, result)`` pairs as runs finish and the caller puts them back in task order.

* :class:`InProcess` (``--jobs 1``): one after the other in this process;
* :class:`LocalPool` (``--jobs N``): a :class:`concurrent.futures.ProcessPoolExecutor` of ``N``
  *spawned* interpreters whose environment sets the BLAS/OpenMP thread counts to 1 before numpy
  loads (``N`` workers each spawning BLAS threads would oversubscribe the cores);
* :class:`DaskCluster` (``--scheduler ADDRESS``): the tasks go to a running
  ``dask.distributed`` scheduler (``tcp://host:8786``, or a cluster object's ``scheduler_address``:
  dask-jobqueue, dask-kubernetes, ``LocalCluster``); the workers must have hqp installed.

Inside every task, :func:`single_threaded_blas` caps the BLAS pools at one thread too (Dask
worker threads, and the in-process case, share a process whose BLAS may have more).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from .solvers import BenchError

#: Environment of the local worker processes: one BLAS / OpenMP thread each.
SINGLE_THREAD_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "BLIS_NUM_THREADS": "1",
    "VECLIB_MAXIMUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1",
}
#: Seconds to wait for a Dask scheduler to answer before giving up with a clear error.
CONNECT_TIMEOUT_S = 10.0


def single_threaded_blas():
    """Context manager capping every loaded BLAS/OpenMP pool at one thread (threadpoolctl)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # a dependency; without it the env vars of the workers still apply
        return contextlib.nullcontext()
    return threadpool_limits(limits=1)


class InProcess:
    """Run the tasks one after the other here (``--jobs 1``)."""

    workers = 1
    in_process = True
    description = "in process (--jobs 1)"

    def run(self, fn: Callable, tasks: Sequence) -> Iterator[tuple[int, Any]]:
        for i, task in enumerate(tasks):
            yield i, fn(task)

    def close(self) -> None:
        pass


class LocalPool:
    """``jobs`` spawned worker processes with single-threaded BLAS."""

    in_process = False

    def __init__(self, jobs: int):
        self.workers = jobs
        self.description = f"{jobs} local worker processes (--jobs {jobs})"
        # The workers inherit os.environ when they are spawned, and a ProcessPoolExecutor spawns
        # them on demand: hold the caps for the pool's lifetime (this process's own BLAS is
        # loaded already and keeps its threads), give the user's environment back on close().
        self._saved = {k: os.environ.get(k) for k in SINGLE_THREAD_ENV}
        os.environ.update(SINGLE_THREAD_ENV)
        self._pool = ProcessPoolExecutor(
            max_workers=jobs, mp_context=multiprocessing.get_context("spawn")
        )

    def run(self, fn: Callable, tasks: Sequence) -> Iterator[tuple[int, Any]]:
        pending = {self._pool.submit(fn, task): i for i, task in enumerate(tasks)}
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    yield pending.pop(future), future.result()
        finally:
            for future in pending:
                future.cancel()

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
        for key, value in self._saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


class DaskCluster:
    """The tasks on a ``dask.distributed`` cluster reached at ``address``."""

    in_process = False

    def __init__(self, address: str):
        try:
            from distributed import Client
        except ImportError as exc:  # an optional extra
            raise BenchError(
                "--scheduler needs dask.distributed: pip install 'hqp[distributed]'"
            ) from exc
        address = str(address).strip()
        _probe(address)
        try:
            self._client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
        except Exception as exc:  # OSError, TimeoutError, ValueError (bad protocol), …
            raise BenchError(
                f"--scheduler {address!r}: cannot reach a Dask scheduler there "
                f"({type(exc).__name__}: {exc}); expected e.g. tcp://host:8786"
            ) from None
        self.workers = max(1, sum(self._client.nthreads().values()))
        self.description = f"Dask scheduler {address} ({self.workers} worker threads)"

    def run(self, fn: Callable, tasks: Sequence) -> Iterator[tuple[int, Any]]:
        from distributed import as_completed

        # pure=False: two equal tasks are still two runs (their timings differ).
        futures = self._client.map(fn, list(tasks), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for future in as_completed(futures, loop=self._client.loop):
                yield index[future.key], future.result()
        finally:
            self._client.cancel(futures)

    def close(self) -> None:
        self._client.close()


def _probe(address: str) -> None:
    """Fail fast and clearly on an address no scheduler can be at: an unknown protocol, a
    malformed host:port, or (tcp/tls) nothing listening there."""
    import socket

    from distributed.comm import parse_address, parse_host_port
    from distributed.comm.registry import get_backend

    hint = "expected e.g. tcp://host:8786"
    try:
        scheme, location = parse_address(address)
        get_backend(scheme)
        host, port = parse_host_port(location) if scheme in ("tcp", "tls") else (None, None)
    except (ValueError, TypeError) as exc:
        raise BenchError(
            f"--scheduler {address!r}: not a scheduler address ({exc}); {hint}"
        ) from None
    if host is None:
        return
    try:
        socket.create_connection((host, int(port or 0)), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        raise BenchError(
            f"--scheduler {address!r}: nothing answers at {host}:{port} ({exc}); is the "
            f"scheduler running? ({hint})"
        ) from None


def validate_jobs(jobs) -> int:
    """``jobs`` as an int ≥ 1, or :class:`BenchError`."""
    try:
        n = int(jobs)
    except (TypeError, ValueError):
        raise BenchError(f"--jobs must be a whole number ≥ 1, got {jobs!r}") from None
    if n != jobs or n < 1:
        raise BenchError(f"--jobs must be a whole number ≥ 1, got {jobs!r}")
    return n


def make_executor(jobs: int = 1, scheduler: str | None = None):
    """The executor for ``--jobs``/``--scheduler`` (the scheduler wins when both are given)."""
    n = validate_jobs(jobs)
    if scheduler is not None:
        return DaskCluster(scheduler)
    return InProcess() if n == 1 else LocalPool(n)


def run_ordered(executor, fn: Callable, tasks: Iterable, on_result=None) -> list:
    """Every task's result, in task order; ``on_result(index, result)`` as each one finishes."""
    tasks = list(tasks)
    results: list = [None] * len(tasks)
    for i, result in executor.run(fn, tasks):
        results[i] = result
        if on_result is not None:
            on_result(i, result)
    return results
