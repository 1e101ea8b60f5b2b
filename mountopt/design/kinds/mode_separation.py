"""``mode_separation``: adjacent natural frequencies of a system at least ``min_hz`` apart.

Not convex in the stiffnesses: the gap between adjacent eigenvalues is neither concave nor
convex.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...io.validate import MISSING
from . import fields
from .base import ConstraintKind, NamedConstraint, Posed, Row, register, row_label

__all__ = ["ModeSeparation"]


@dataclass(frozen=True)
class ModeSeparation(NamedConstraint):
    """Adjacent natural frequencies of ``system`` at least ``min_hz`` apart."""

    min_hz: float
    system: str = "grounded"


@register
class ModeSeparationKind(ConstraintKind):
    kind = "mode_separation"
    doc_order = 20
    spec = ModeSeparation
    keys = ("system", "min_hz")
    doc_keys = "`system`, `min_hz` (required)"
    doc_meaning = "adjacent frequencies at least `min_hz` apart"

    def parse(self, reader, problem, entry, key):
        lo = reader.number(entry.get("min_hz", 0.0), f"{key}.min_hz", minimum=0.0)
        system = fields.system(reader, problem, entry, key)
        if "min_hz" not in entry:
            raise reader.error(f"{key}.min_hz", MISSING, "give the minimum separation in Hz")
        return ModeSeparation(min_hz=lo, system=system, name=entry.get("name"))

    def rows(self, c, ctx):
        modes = ctx.modes(c.system, ordered=True)
        rows = []
        for i in range(modes.count - 1):
            gap = modes.frequency_hz(i + 1) - modes.frequency_hz(i)
            rows.append(Row(row_label(c, f"{c.system} modes #{i + 1}-#{i + 2} separation"), gap,
                            c.min_hz, np.inf, "Hz", lambda gap=gap: Posed(gap, c.min_hz, np.inf)))
        return rows

    def convex_refusal(self, c, problem):
        return "mode_separation: the gap between adjacent eigenvalues is not convex"
