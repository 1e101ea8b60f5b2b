"""Exceptions raised by mountopt.

Every exception subclasses a built-in one (as python-control does), so callers can catch
``ValueError`` without importing mountopt, and the CLI can turn any :class:`MountoptError` into
one line on stderr and exit status 2.
"""

from __future__ import annotations

__all__ = [
    "MountoptError",
    "ProblemFileError",
    "ModelError",
    "SolverError",
]


class MountoptError(Exception):
    """Base class of every error mountopt raises on purpose."""


class ProblemFileError(MountoptError, ValueError):
    """A problem file is unreadable or invalid.

    Parameters
    ----------
    file : str
        Path of the problem file (or ``"<dict>"`` for in-memory data).
    key : str
        Dotted key path of the offending entry, e.g. ``"mounts[2].stiffness_N_per_mm"``.
    received : object
        The value found (``None`` when the key is missing).
    allowed : str
        What would have been accepted.
    """

    def __init__(self, file: str, key: str, received: object, allowed: str):
        self.file = str(file)
        self.key = key
        self.received = received
        self.allowed = allowed
        shown = _short_repr(received)
        super().__init__(f"{self.file}: key '{key}': got {shown}; {allowed}")


class ModelError(MountoptError, ValueError):
    """A model is physically invalid (e.g. the mounts cannot carry the powerplant)."""


class SolverError(MountoptError, RuntimeError):
    """A numerical solver returned a status that mountopt does not accept as success."""


def _short_repr(value: object, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
