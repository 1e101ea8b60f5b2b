"""``load_force``: each listed mount's local force under a load case within ±limit along u, v,
w (``docs/loads.md``). Not convex: refused by the stiffness SDP."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...model.curves import AXES
from . import fields
from .base import ConstraintKind, NamedConstraint, Posed, Row, register, row_label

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
        rows = []
        for name in c.mounts or ctx.mount_names():
            force = state.force(name)
            for a, limit in enumerate(c.limits):
                if math.isfinite(limit):
                    rows.append(Row(row_label(c, f"mount {name} {AXES[a]} force under "
                                                 f"{c.case.name}"),
                                    force[a], -limit, limit, "N",
                                    lambda a=a, limit=limit, force=force:
                                    Posed(force[a] / limit, -1.0, 1.0)))
        return rows

    def convex_refusal(self, c, problem):
        return ("load_force: a force at a load case's equilibrium on the rate curves is not "
                "convex in the stiffnesses (non-linear static limits are for the layout stage)")
