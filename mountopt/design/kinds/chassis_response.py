"""``chassis_response`` objective: the mass-weighted chassis acceleration at idle,
``ω² √(q_cᴴ M(c) q_c / m_c)`` [m/s²], exact (eq. 14) or order-N (eq. 24).

The responses are the contexts' (verifier: direct solves; NLP: response variables). Not convex
in the stiffnesses.
"""

from __future__ import annotations

from .base import ObjectiveKind, register


@register
class ChassisResponseObjective(ObjectiveKind):
    kind = "chassis_response"
    unit = "m/s²"
    doc_order = 10
    keys = ("order",)
    needs_idle = True
    needs_chassis = True
    doc_term = ("mass-weighted chassis acceleration at idle `ω² √(q_cᴴ M(c) q_c / m_c)` [m/s²]: "
                "exact (eq. 14) or, with `order = N` (1–50), the order-N Neumann response "
                "(eq. 24)")

    def parse(self, reader, entry, key):
        if "order" not in entry:
            return {}
        return {"order": reader.integer(entry["order"], f"{key}.order", minimum=1, maximum=50)}

    def key(self, objective):
        if objective.order is None:
            return self.kind
        return f"{self.kind}_order_{objective.order}"

    def value(self, objective, ctx):
        return ctx.chassis_response(objective.order)

    def convex_refusal(self, objective, problem, active):
        return "not convex in the stiffnesses"
