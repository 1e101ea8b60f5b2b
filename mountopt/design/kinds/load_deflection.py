"""``load_deflection``: each listed mount's local deflection under a load case, on its rate
curves, within ±limit along u, v, w (``docs/loads.md``).

The deflection is that of the case's static equilibrium ``R(q) = F`` (the verifier: its own
Newton solve; the NLP: q as variables with the equilibrium equations). Not convex: refused by
the stiffness SDP.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...model.curves import AXES
from ...units import MM
from . import fields
from .base import ConstraintKind, NamedConstraint, register, symmetric_axis_rows

__all__ = ["LoadDeflectionLimit"]


@dataclass(frozen=True)
class LoadDeflectionLimit(NamedConstraint):
    """``|δ_a| ≤ limit_a`` for each listed mount under ``case``.

    Attributes
    ----------
    case : LoadCase
    mounts : tuple of str
        Mount names (all when empty).
    limits : tuple of 3 floats [m]
        u, v, w (inf = free).
    """

    case: object
    mounts: tuple
    limits: tuple


@register
class LoadDeflectionKind(ConstraintKind):
    kind = "load_deflection"
    doc_order = 90
    spec = LoadDeflectionLimit
    keys = ("case", "mounts", "max_mm")
    doc_keys = "`case` (a load case, docs/loads.md), `mounts` (default all), `max_mm = [u, v, w]`"
    doc_meaning = ("each mount's local deflection at the case's static equilibrium on the rate "
                   "curves within ±limit")

    def parse(self, reader, problem, entry, key):
        return LoadDeflectionLimit(case=fields.load_case(reader, problem, entry, key),
                                   mounts=fields.mount_list(reader, problem, entry, key),
                                   limits=fields.axis_limits(reader, entry, key, "max_mm",
                                                                  MM),
                                   name=entry.get("name"))

    def rows(self, c, ctx):
        state = ctx.load_case(c.case)
        return [row for name in c.mounts or ctx.mount_names()
                for row in symmetric_axis_rows(
                    c, lambda a, name=name: f"mount {name} {AXES[a]} under {c.case.name}",
                    state.deflection(name), c.limits, "mm", MM)]

    def convex_refusal(self, c, problem):
        return ("load_deflection: a deflection at a load case's equilibrium on the rate curves "
                "is not convex in the stiffnesses (non-linear static limits are for the layout "
                "stage)")
