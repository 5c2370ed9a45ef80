"""One BLAS thread for control-sized matrices (docs/performance.md).

Multi-threaded BLAS/LAPACK pays off on large matrices only: on the 13 × 13 (up to 50 × 50)
matrices of a control step the threads' start-up and synchronisation cost more than the work
(measured on this project's 2-core machine: a 50 × 50 SVD 5 ms with 2 threads, 0.36 ms with 1).
:func:`limit_blas_threads` caps the already loaded BLAS libraries through ``threadpoolctl`` and
sets the usual environment variables so that worker processes started later (``hqp bench``)
inherit the cap.
"""

from __future__ import annotations

import os

#: BLAS threads of the CLI, the controller and the benchmark workers.
BLAS_THREADS = 1
_ENV_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")


def limit_blas_threads(threads: int = BLAS_THREADS) -> None:
    """Cap BLAS threads here and in child processes (unless the user set the variables)."""
    for var in _ENV_VARS:
        os.environ.setdefault(var, str(threads))
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # the environment variables still reach worker processes
        return
    import numpy.linalg  # noqa: F401  (load the BLAS numpy uses, so that the cap reaches it)

    threadpool_limits(limits=threads, user_api="blas")
