"""``load_force``: each listed mount's local force under a load case within ±limit along u, v,
w (``docs/loads.md``). Not convex: refused by the stiffness SDP."""

from __future__ import annotations

from dataclasses import dataclass

from ...model.curves import AXES
from . import fields
from .base import ConstraintKind, NamedConstraint, register, symmetric_axis_rows

__all__ = ["LoadForceLimit"]


@dataclass(frozen=True)
class LoadForceLimit(NamedConstraint):
    """``|f_a| ≤ limit_a`` [N] for each listed mount under ``case``."""

    case: object
    mounts: tuple
    limits: tuple


@register
class LoadForceKind(ConstraintKind):
    kind = "load_force"
    doc_order = 91
    spec = LoadForceLimit
    keys = ("case", "mounts", "max_N")
    doc_keys = "`case`, `mounts` (default all), `max_N = [u, v, w]`"
    doc_meaning = "each mount's local force at the case's equilibrium within ±limit"

    def parse(self, reader, problem, entry, key):
        return LoadForceLimit(case=fields.load_case(reader, problem, entry, key),
                              mounts=fields.mount_list(reader, problem, entry, key),
                              limits=fields.axis_limits(reader, entry, key, "max_N", 1.0),
                              name=entry.get("name"))

    def rows(self, c, ctx):
        state = ctx.load_case(c.case)
        return [row for name in c.mounts or ctx.mount_names()
                for row in symmetric_axis_rows(
                    c, lambda a, name=name: f"mount {name} {AXES[a]} force under {c.case.name}",
                    state.force(name), c.limits, "N")]

    def convex_refusal(self, c, problem):
        return ("load_force: a force at a load case's equilibrium on the rate curves is not "
                "convex in the stiffnesses (non-linear static limits are for the layout stage)")
