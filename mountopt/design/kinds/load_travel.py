"""``load_travel`` objective: the largest local travel ``max |δ|`` of the listed mounts and axes
under a load case, on the rate curves [m] (``docs/loads.md``).

The verifier takes the maximum of its own Newton solution; the NLP minimises it exactly in
epigraph form (a variable t with ``−t ≤ δ_k ≤ t``), which is smooth. Not convex in the
stiffnesses: refused by the SDP.
"""

from __future__ import annotations

from . import fields
from .base import ObjectiveKind, register


@register
class LoadTravelObjective(ObjectiveKind):
    kind = "load_travel"
    unit = "m"
    doc_order = 90
    keys = ("case", "mounts", "axes")
    doc_term = ("`max |δ|` over the listed `mounts` (default all) and `axes` (default u, v, w) "
                "at the equilibrium of load case `case` on the rate curves [m]")

    def parse_in_problem(self, reader, problem, entry, key):
        return {"case": fields.load_case(reader, problem, entry, key),
                "mounts": fields.mount_list(reader, problem, entry, key),
                "axes": fields.axis_list(reader, entry, key)}

    def key(self, objective):
        return f"{self.kind}[{objective.case.name}]"

    def value(self, objective, ctx):
        names = objective.mounts or ctx.mount_names()
        return ctx.largest_travel(objective.case, names, objective.axes)

    def convex_refusal(self, objective, problem, active):
        return ("load_travel: the travel at a load case's equilibrium on the rate curves is not "
                "convex in the stiffnesses")

    def convex_term(self, objective, ctx, weight):  # pragma: no cover - always refused
        raise NotImplementedError("load_travel is refused by convex_refusal")
