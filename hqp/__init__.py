"""hqp: hierarchical task-priority control (cascaded QP and iCAT).

>>> import numpy as np, hqp
>>> levels = [[hqp.Inequality(np.eye(2)[:1], upper=[0.2], name="limit")],
...           [hqp.Equality([[1.0, 1.0]], [1.0], name="sum")]]
>>> hqp.CascadeQP(backend="quadprog").solve(levels).x     # array([0.2, 0.8])
"""

from .backends import BACKEND_SETTINGS, available_backends
from .bells import dec, inc
from .cascade import CascadeQP
from .errors import (
    BackendError,
    BoundsError,
    ConfigurationError,
    DataTypeError,
    HqpError,
    NonFiniteError,
    ShapeError,
    UnknownBackendError,
)
from .icat import ICAT, icat_pinv, icat_task, reg_pinv
from .lexls import LexLSFormatError, read_lexls
from .numerics import CascadeNumerics
from .rotations import cart_error, reduced_versor_lemma, saturate, versor_lemma
from .solution import Solution
from .tasks import DEFAULT_ICAT_PARAMS, Equality, Inequality, Task

__version__ = "0.1.0"

__all__ = [
    "BACKEND_SETTINGS",
    "DEFAULT_ICAT_PARAMS",
    "ICAT",
    "BackendError",
    "BoundsError",
    "CascadeQP",
    "CascadeNumerics",
    "ConfigurationError",
    "DataTypeError",
    "Equality",
    "HqpError",
    "Inequality",
    "LexLSFormatError",
    "NonFiniteError",
    "ShapeError",
    "Solution",
    "Task",
    "UnknownBackendError",
    "available_backends",
    "cart_error",
    "dec",
    "icat_pinv",
    "icat_task",
    "inc",
    "read_lexls",
    "reduced_versor_lemma",
    "reg_pinv",
    "saturate",
    "versor_lemma",
]
