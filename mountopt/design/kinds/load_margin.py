"""``load_margin``: under a load case, every listed mount keeps a margin to its own travel and
force limits (``travel_limit_mm``, ``force_limit_N`` of ``[[mounts]]``, ``docs/loads.md``):
``limit − |δ| ≥ min_travel_mm`` and ``limit − |f| ≥ min_force_N`` on every axis with a limit.

The NLP poses ``|δ| ≤ limit − margin`` as ``−1 ≤ δ / (limit − margin) ≤ 1`` (smooth). Not
convex: refused by the stiffness SDP.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...model import backend as bk
from ...model.curves import AXES
from ...units import MM
from . import fields
from .base import ConstraintKind, NamedConstraint, Posed, Row, register, row_label

__all__ = ["LoadMargin"]


@dataclass(frozen=True)
class LoadMargin(NamedConstraint):
    """Margins ≥ ``min_travel`` [m] and ``min_force`` [N] to the mounts' limits under ``case``."""

    case: object
    mounts: tuple
    min_travel: float = 0.0
    min_force: float = 0.0


@register
class LoadMarginKind(ConstraintKind):
    kind = "load_margin"
    doc_order = 92
    spec = LoadMargin
    keys = ("case", "mounts", "min_travel_mm", "min_force_N")
    doc_keys = "`case`, `mounts` (default all), `min_travel_mm` (0), `min_force_N` (0)"
    doc_meaning = ("margins to each mount's own `travel_limit_mm` and `force_limit_N` at the "
                   "case's equilibrium, at least the minimum")

    def parse(self, reader, problem, entry, key):
        travel = reader.number(entry.get("min_travel_mm", 0.0), f"{key}.min_travel_mm",
                               minimum=0.0) * MM
        force = reader.number(entry.get("min_force_N", 0.0), f"{key}.min_force_N", minimum=0.0)
        names = fields.mount_list(reader, problem, entry, key) or tuple(
            m.name for m in problem.vehicle.mounts)
        limited = [m for m in names if problem.vehicle.mount(m).characteristic is not None]
        if not limited:
            raise reader.error(f"{key}.mounts", list(names),
                               "expected mounts with travel_limit_mm or force_limit_N")
        for name in names:
            laws = problem.vehicle.mount(name).characteristic
            if laws is None:
                continue
            for a in range(3):
                for what, limit, margin in (("travel_limit_mm", laws.travel_limit[a], travel),
                                            ("force_limit_N", laws.force_limit[a], force)):
                    if math.isfinite(limit) and margin >= limit:
                        raise reader.error(f"{key}.min_travel_mm" if what[0] == "t"
                                           else f"{key}.min_force_N", margin,
                                           f"expected a margin below mount '{name}' "
                                           f"{what} on {AXES[a]}")
        return LoadMargin(case=fields.load_case(reader, problem, entry, key), mounts=names,
                          min_travel=travel, min_force=force, name=entry.get("name"))

    def rows(self, c, ctx):
        state = ctx.load_case(c.case)
        rows = []
        for name in c.mounts:
            delta, force = state.deflection(name), state.force(name)
            for values, limits, margin, unit, scale, what in (
                    (delta, state.travel_limit(name), c.min_travel, "mm", MM, "travel"),
                    (force, state.force_limit(name), c.min_force, "N", 1.0, "force")):
                for a in np.flatnonzero(np.isfinite(limits)):
                    allowed = float(limits[a]) - margin
                    rows.append(Row(
                        row_label(c, f"mount {name} {AXES[a]} {what} margin under "
                                     f"{c.case.name}"),
                        (float(limits[a]) - bk.absolute(values[a])) / scale, margin / scale,
                        math.inf, unit,
                        lambda a=a, allowed=allowed, values=values:
                        Posed(values[a] / allowed, -1.0, 1.0)))
        return rows

    def convex_refusal(self, c, problem):
        return ("load_margin: margins at a load case's equilibrium on the rate curves are not "
                "convex in the stiffnesses (non-linear static limits are for the layout stage)")
