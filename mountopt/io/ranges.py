"""Physical ranges of the numbers in a problem file, in the file's units.

Every number read through :class:`~mountopt.io.validate.FileReader` is checked against the range
of its quantity, found from its key: the unit suffix of the key (``position_mm`` → a length in
mm) or, for the few keys without a unit, the key's name (``loss_factor``, ``rpm``). A key inside
a table (``optimize.variables[0].position_mm.lower``) takes the range of the nearest segment that
names one. The ranges are generous bounds of what a vehicle can hold, chosen so that every
accepted number keeps the eigenvalue problems of eqs. (10)–(13) finite in double precision; the
callers add the tighter, key-specific limits (a mass > 0, a stiffness ≥ 0, a share ≤ 100 %).
The table is documented in ``docs/problem-format.md`` ("Ranges").
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["Range", "RANGES", "FALLBACK", "INTEGER_MAXIMUM", "range_of"]


@dataclass(frozen=True)
class Range:
    """The magnitude limit of one quantity.

    Attributes
    ----------
    what : str
        The quantity, in words (used in messages).
    limit : float
        Largest magnitude accepted, in ``unit``.
    unit : str
        The file's unit (``""`` for a dimensionless number).
    """

    what: str
    limit: float
    unit: str

    def describe(self) -> str:
        """``"|value| ≤ 1e+05 mm (a length)"``, as messages and the docs show it."""
        unit = f" {self.unit}" if self.unit else ""
        return f"|value| ≤ {self.limit:g}{unit} ({self.what})"


# Ordered: the first entry whose pattern ends the key segment wins (longest suffixes first).
RANGES: tuple[tuple[str, Range], ...] = (
    ("_N_s_per_mm", Range("a damping", 1e5, "N·s/mm")),
    # Frequency-dependent mounts (docs/dynamic-mounts.md); before "_N" and "_mm".
    ("_mm5_per_N", Range("a chamber compliance", 1e12, "mm⁵/N")),
    ("_N_s_per_m5", Range("a fluid resistance", 1e14, "N·s/m⁵")),
    ("_kg_per_m4", Range("a fluid inertia", 1e13, "kg/m⁴")),
    ("_mm2", Range("an area", 1e8, "mm²")),
    ("_s", Range("a time", 1e4, "s")),
    ("_N_m_per_rad", Range("a moment per radian", 1e12, "N·m/rad")),
    ("_N_per_rad", Range("a force per radian", 1e12, "N/rad")),
    ("_N_per_mm", Range("a stiffness", 1e6, "N/mm")),
    ("_kg_m2", Range("an inertia", 1e7, "kg·m²")),
    ("_kg", Range("a mass", 1e6, "kg")),
    ("_mm", Range("a length or position", 1e5, "mm")),
    ("_deg", Range("an angle", 360.0, "deg")),
    ("_hz", Range("a frequency", 1e5, "Hz")),
    ("_N_m", Range("a torque or moment", 1e6, "N·m")),
    ("_N", Range("a force", 1e8, "N")),
    ("_percent", Range("a percentage", 1e3, "%")),
    ("rpm", Range("an engine speed", 1e5, "rev/min")),
    ("loss_factor", Range("a loss factor", 2.0, "")),
    ("axis", Range("a direction component", 1e6, "")),
    ("factors", Range("a factor", 1e3, "")),
    ("weight", Range("a weight", 1e6, "")),
    ("weights", Range("a weight", 1e6, "")),
    ("value", Range("a ratio", 1e6, "")),
    ("tolerance", Range("a tolerance", 1e3, "")),
    ("tol", Range("a tolerance", 1e3, "")),
    # Load cases and mount characteristics (docs/loads.md).
    ("dynamic_to_static", Range("a dynamic-to-static factor", 1e2, "")),
    ("ratio", Range("a gear or drive ratio", 1e3, "")),
    ("efficiency", Range("an efficiency", 1.0, "")),
    ("_g", Range("an acceleration", 1e3, "g")),
)
"""Pattern (end of a key segment) → range."""

FALLBACK = Range("a dimensionless number", 1e9, "")
"""The range of a number whose key names no quantity above."""

INTEGER_MAXIMUM = 2**31 - 1
"""Largest integer accepted anywhere (IPOPT's options are C ``int``)."""

_INDEX = re.compile(r"\[[^\]]*\]")


def range_of(key: str) -> Range:
    """The range of the number at ``key`` (a dotted key path, as in error messages)."""
    for segment in reversed(_INDEX.sub("", key).split(".")):
        for pattern, found in RANGES:
            if segment.endswith(pattern) and (
                    segment == pattern or pattern.startswith("_")
                    or segment.endswith("_" + pattern)):
                return found
    return FALLBACK
