"""Validation helpers for problem files.

A :class:`FileReader` knows the file it reads, so every error names the file, the key path,
the value received and what is allowed. The other layers (analysis settings, identification,
optimisation) validate their own sections with the same reader, so all messages look alike.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np

from ..errors import ProblemFileError
from .ranges import INTEGER_MAXIMUM, range_of

__all__ = ["FileReader", "MISSING", "as_float"]


class _Missing:
    def __repr__(self):
        return "nothing (the key is missing)"


MISSING = _Missing()


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def as_float(value) -> float | None:
    """``float(value)`` for a TOML number, None when it is no number or too large for a float.

    This is the one conversion of a file's number to a float: an integer beyond the float range
    (``1`` followed by 400 zeros) gives None here instead of an ``OverflowError``.
    """
    if not _is_number(value):
        return None
    try:
        return float(value)
    except OverflowError:
        return None


class FileReader:
    """Typed, checked access to the data of one problem file.

    Parameters
    ----------
    file : str
        Path shown in error messages.
    """

    def __init__(self, file: str):
        self.file = str(file)

    def error(self, key: str, received, allowed: str) -> ProblemFileError:
        """Build (not raise) the error for ``key``."""
        return ProblemFileError(self.file, key, received, allowed)

    # --- tables ---------------------------------------------------------------------------
    def table(
        self,
        value,
        key: str,
        allowed: Iterable[str],
        required: Iterable[str] = (),
    ) -> Mapping:
        """Check that ``value`` is a table with only ``allowed`` keys and all ``required`` keys."""
        if not isinstance(value, Mapping):
            raise self.error(key or "<top level>", value, "expected a table")
        allowed = list(allowed)
        for name in value:
            if name not in allowed:
                import difflib  # only for an error message (its import is 15 ms)

                close = difflib.get_close_matches(name, allowed, n=1, cutoff=0.6)
                hint = f"did you mean '{close[0]}'? " if close else ""
                raise self.error(
                    _join(key, name),
                    value[name],
                    f"unknown key; {hint}allowed keys here are {sorted(allowed)}",
                )
        for name in required:
            if name not in value:
                raise self.error(_join(key, name), MISSING, "this key is required")
        return value

    def table_list(self, value, key: str, minimum: int = 0) -> list:
        """Check that ``value`` is an array of tables (``[[...]]``) with at least ``minimum``."""
        if not isinstance(value, list) or not all(isinstance(v, Mapping) for v in value):
            raise self.error(key, value, "expected an array of tables ([[" + key + "]])")
        if len(value) < minimum:
            raise self.error(key, value, f"expected at least {minimum} entries")
        return value

    # --- scalars --------------------------------------------------------------------------
    def number(self, value, key: str, minimum=None, exclusive_minimum=None, maximum=None) -> float:
        """A finite float within the physical range of its quantity (:mod:`.ranges`), optionally
        bounded further."""
        number = as_float(value)
        if number is None:
            raise self.error(key, value, "expected a number" if not _is_number(value) else
                             f"expected a number with {range_of(key).describe()}")
        if not math.isfinite(number):
            raise self.error(key, value, "expected a finite number (not NaN or inf)")
        if minimum is not None and number < minimum:
            raise self.error(key, value, f"expected a number ≥ {minimum}")
        if exclusive_minimum is not None and number <= exclusive_minimum:
            raise self.error(key, value, f"expected a number > {exclusive_minimum}")
        if maximum is not None and number > maximum:
            raise self.error(key, value, f"expected a number ≤ {maximum}")
        self._check_range(number, value, key)
        return number

    def _check_range(self, numbers, value, key: str, what: str = "a number") -> None:
        """Raise unless every finite entry of ``numbers`` is within the range of ``key``."""
        found = range_of(key)
        finite = np.asarray(numbers, dtype=float)
        finite = finite[np.isfinite(finite)]
        if finite.size and np.max(np.abs(finite)) > found.limit:
            raise self.error(key, value, f"expected {what} with {found.describe()}, "
                                         "see docs/problem-format.md (Ranges)")

    def integer(self, value, key: str, minimum=None, maximum=None) -> int:
        """An integer, optionally bounded; never above :data:`~.ranges.INTEGER_MAXIMUM`."""
        if not isinstance(value, int) or isinstance(value, bool):
            raise self.error(key, value, "expected an integer")
        if maximum is None or maximum > INTEGER_MAXIMUM:
            maximum = INTEGER_MAXIMUM
        if minimum is not None and value < minimum:
            raise self.error(key, value, f"expected an integer ≥ {minimum}")
        if maximum is not None and value > maximum:
            raise self.error(key, value, f"expected an integer ≤ {maximum}")
        return value

    def string(self, value, key: str) -> str:
        """A string."""
        if not isinstance(value, str):
            raise self.error(key, value, "expected a string")
        return value

    def boolean(self, value, key: str) -> bool:
        """A boolean (``true`` / ``false``)."""
        if not isinstance(value, bool):
            raise self.error(key, value, "expected true or false")
        return value

    def choice(self, value, key: str, options: Iterable[str]) -> str:
        """One string out of ``options``."""
        options = list(options)
        if not isinstance(value, str) or value not in options:
            import difflib

            close = difflib.get_close_matches(str(value), options, n=1, cutoff=0.6)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise self.error(key, value, f"expected one of {options}{hint}")
        return value

    # --- arrays ---------------------------------------------------------------------------
    def array(self, value, key: str, shape: tuple, minimum=None, allow_inf: bool = False):
        """A float array of the given shape, optionally with a lower bound.

        Entries must be finite, except that ``+inf`` is accepted when ``allow_inf`` (e.g. "no
        limit" in a list of limits). NaN is never accepted.
        """
        what = "a list of " + " × ".join(str(n) for n in shape) + " numbers"
        try:
            array = np.array(value, dtype=object)
        except ValueError:
            raise self.error(key, value, f"expected {what}") from None
        if array.shape != tuple(shape) or not all(_is_number(v) for v in array.flat):
            raise self.error(key, value, f"expected {what}")
        floats = [as_float(v) for v in array.flat]
        if any(v is None for v in floats):
            raise self.error(key, value, f"expected {what}, each with {range_of(key).describe()}")
        array = np.array(floats, dtype=float).reshape(shape)
        bad = np.isnan(array) | (np.isinf(array) & ~(allow_inf & (array > 0)))
        if np.any(bad):
            allowed = "finite or +inf" if allow_inf else "finite (not NaN or inf)"
            raise self.error(key, value, f"expected {what}, all {allowed}")
        if minimum is not None and np.any(array < minimum):
            raise self.error(key, value, f"expected {what}, each ≥ {minimum}")
        self._check_range(array, value, key, what)
        return array

    def vector(self, value, key: str, length: int = 3, minimum=None, allow_inf: bool = False):
        """A float vector of ``length`` entries (see :meth:`array`)."""
        return self.array(value, key, (length,), minimum=minimum, allow_inf=allow_inf)

    def string_list(self, value, key: str) -> list[str]:
        """A list of strings."""
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.error(key, value, "expected a list of strings")
        return list(value)


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name
