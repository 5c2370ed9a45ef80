"""The library's exception family: every error hqp raises derives from :class:`HqpError`."""

from __future__ import annotations


class HqpError(Exception):
    """Root of every error raised by hqp."""


class ShapeError(HqpError, ValueError):
    """An array has the wrong shape (message names the task and the array)."""


class NonFiniteError(HqpError, ValueError):
    """An input contains NaN or Inf where a finite number is required."""


class DataTypeError(HqpError, TypeError):
    """An input is not real numbers (complex values, strings, objects)."""


class BoundsError(HqpError, ValueError):
    """An inequality task has ``lower > upper`` on some row."""


class UnknownBackendError(HqpError, KeyError):
    """The requested QP backend is unknown or not installed (message lists the installed ones)."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class BackendError(HqpError, RuntimeError):
    """A QP backend failed; the message names the priority level and the backend status."""

    def __init__(self, message: str, *, level: int | None = None, backend: str | None = None):
        super().__init__(message)
        self.level = level
        self.backend = backend


class ConfigurationError(HqpError, ValueError):
    """Inconsistent parameters (e.g. tasks of one level with different iCAT parameters)."""
